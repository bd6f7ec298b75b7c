#include "server/latency_histogram.h"

#include <thread>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace stylemotion::server {
namespace {

using ::testing::ElementsAre;

TEST(LatencyHistogram, CountsEachObservationInTheFirstBucketAtOrAboveIt) {
  LatencyHistogram histogram({0.001, 0.01, 0.1});
  histogram.Observe(absl::Microseconds(500));  // <= 0.001
  histogram.Observe(absl::Milliseconds(1));    // == a bound: that bucket
  histogram.Observe(absl::Milliseconds(20));   // <= 0.1
  histogram.Observe(absl::Seconds(3));         // +Inf only
  histogram.Observe(-absl::Milliseconds(5));   // counted as 0
  const LatencyHistogram::Snapshot s = histogram.Read();
  EXPECT_THAT(s.upper_bounds, ElementsAre(0.001, 0.01, 0.1));
  EXPECT_THAT(s.cumulative, ElementsAre(3, 3, 4));
  EXPECT_EQ(s.count, 5);
  EXPECT_NEAR(s.sum_seconds, 0.0005 + 0.001 + 0.02 + 3, 1e-9);
}

TEST(LatencyHistogram, DefaultBoundsIncreaseFrom100MicrosecondsTo5Seconds) {
  const std::vector<double> bounds = LatencyHistogram::DefaultUpperBounds();
  ASSERT_FALSE(bounds.empty());
  EXPECT_DOUBLE_EQ(bounds.front(), 1e-4);
  EXPECT_DOUBLE_EQ(bounds.back(), 5);
  for (size_t i = 1; i < bounds.size(); ++i)
    EXPECT_LT(bounds[i - 1], bounds[i]);
  const LatencyHistogram::Snapshot empty = LatencyHistogram().Read();
  EXPECT_EQ(empty.count, 0);
  EXPECT_EQ(empty.cumulative.size(), bounds.size());
}

// Observations from many threads at once are all counted, none twice.
TEST(LatencyHistogram, ConcurrentObservationsAreAllCounted) {
  LatencyHistogram histogram({0.001, 0.01});
  constexpr int kThreads = 4, kEach = 20000;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&histogram, t] {
      for (int i = 0; i < kEach; ++i)
        histogram.Observe(t % 2 == 0 ? absl::Microseconds(100)
                                     : absl::Milliseconds(5));
    });
  }
  for (std::thread& thread : threads) thread.join();
  const LatencyHistogram::Snapshot s = histogram.Read();
  EXPECT_EQ(s.count, kThreads * kEach);
  EXPECT_THAT(s.cumulative, ElementsAre(2 * kEach, 4 * kEach));
  EXPECT_NEAR(s.sum_seconds, 2 * kEach * (0.0001 + 0.005), 1e-6);
}

}  // namespace
}  // namespace stylemotion::server
