// The server's monotonic clock and its mapping onto the wall clock, which
// clients read as Frame.due_unix_micros: one moment must map to one wall time,
// however the server's threads are preempted.
#include "server/monotonic_clock.h"

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "absl/time/clock.h"
#include "gtest/gtest.h"

namespace stylemotion::server {
namespace {

TEST(MonotonicClock, AdvancesAndReadsAsTheWallClock) {
  const absl::Time before = MonotonicNow();
  absl::SleepFor(absl::Milliseconds(20));
  const absl::Time after = MonotonicNow();
  EXPECT_GE(after - before, absl::Milliseconds(20));
  // Anchored to the wall clock at its first use: close to it while nothing
  // steps the wall clock.
  EXPECT_LT(absl::AbsDuration(ToWallTime(after) - absl::Now()),
            absl::Milliseconds(50));
}

// ToWallTime reads two clocks. A thread preempted between the reads (a loaded
// machine: here, spinning threads on every core) must not shift the result,
// or consecutive frames' due times stop being whole frame periods apart.
TEST(MonotonicClock, OneMomentMapsToOneWallTimeUnderPreemption) {
  std::atomic<bool> stop{false};
  std::vector<std::thread> spinners;
  // Two per core, at most 8 (hardware_concurrency counts a container's host
  // cores); ctest runs this test alone (RUN_SERIAL), so it slows no other.
  const unsigned cores =
      std::clamp(std::thread::hardware_concurrency(), 1u, 4u);
  for (unsigned i = 0; i < 2 * cores; ++i) {
    spinners.emplace_back([&] {
      volatile uint64_t n = 0;
      while (!stop.load(std::memory_order_relaxed)) n = n + 1;
    });
  }
  const absl::Time moment = MonotonicNow();
  absl::Time lowest = absl::InfiniteFuture(), highest = absl::InfinitePast();
  const absl::Time end = absl::Now() + absl::Seconds(1);
  int calls = 0;
  while (absl::Now() < end) {
    for (int i = 0; i < 1000; ++i, ++calls) {
      const absl::Time wall = ToWallTime(moment);
      lowest = std::min(lowest, wall);
      highest = std::max(highest, wall);
    }
  }
  stop = true;
  for (std::thread& spinner : spinners) spinner.join();
  // A frame period at 30 fps is 33,333 us; clients need its microseconds.
  // Idle, the spread is under 1 us; 5 us leaves room for slow clock reads
  // (a clocksource without vDSO), and a preempted pair would add milliseconds.
  EXPECT_LT(highest - lowest, absl::Microseconds(5)) << calls << " calls";
}

}  // namespace
}  // namespace stylemotion::server
