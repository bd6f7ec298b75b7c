// The entry points every fuzz target defines, as libFuzzer calls them. Built
// with clang's -fsanitize=fuzzer (STYLEMOTION_FUZZ, scripts/fuzz.sh) the
// fuzzer drives them; otherwise replay_main.cc runs them over the committed
// corpus, so every input that once crashed stays a ctest.
#ifndef STYLEMOTION_TESTS_FUZZ_FUZZ_TARGET_H_
#define STYLEMOTION_TESTS_FUZZ_FUZZ_TARGET_H_

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

// A broken invariant: report it and abort, so the fuzzer keeps the input.
#define FUZZ_CHECK(cond)                                               \
  do {                                                                 \
    if (!(cond)) {                                                     \
      std::fprintf(stderr, "%s:%d: FUZZ_CHECK(%s) failed\n", __FILE__, \
                   __LINE__, #cond);                                   \
      std::abort();                                                    \
    }                                                                  \
  } while (0)

#endif  // STYLEMOTION_TESTS_FUZZ_FUZZ_TARGET_H_
