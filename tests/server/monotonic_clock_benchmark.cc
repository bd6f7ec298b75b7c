// What mapping a frame's due time onto the wall clock costs (ToWallTime, once
// per frame written), against the single clock reads it is made of.
#include <chrono>

#include "benchmark/benchmark.h"
#include "server/monotonic_clock.h"

namespace stylemotion::server {
namespace {

void BM_ToWallTime(benchmark::State& state) {
  const absl::Time due = MonotonicNow();
  for (auto _ : state) benchmark::DoNotOptimize(ToWallTime(due));
}
BENCHMARK(BM_ToWallTime);

void BM_MonotonicNow(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(MonotonicNow());
}
BENCHMARK(BM_MonotonicNow);

void BM_SystemClockNow(benchmark::State& state) {
  for (auto _ : state)
    benchmark::DoNotOptimize(std::chrono::system_clock::now());
}
BENCHMARK(BM_SystemClockNow);

}  // namespace
}  // namespace stylemotion::server

BENCHMARK_MAIN();
