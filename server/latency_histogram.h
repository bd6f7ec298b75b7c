// A Prometheus histogram of durations (seconds): fixed bucket upper bounds,
// observed from any thread without a lock (a few relaxed atomic adds, cheap
// enough for every frame). A snapshot's buckets and count always agree (the
// count is their total); its sum may be one racing observation ahead of or
// behind them.
#ifndef STYLEMOTION_SERVER_LATENCY_HISTOGRAM_H_
#define STYLEMOTION_SERVER_LATENCY_HISTOGRAM_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "absl/time/time.h"

namespace stylemotion::server {

class LatencyHistogram {
 public:
  // 100 us to 5 s in 1-2.5-5 steps: a tick's step (~1 ms), a frame period
  // (33 ms) and a style transition (~1 s) each fall in the middle of a range.
  static std::vector<double> DefaultUpperBounds();

  // `upper_bounds` in seconds, strictly increasing and finite; an implicit
  // +Inf bucket follows.
  explicit LatencyHistogram(
      std::vector<double> upper_bounds = DefaultUpperBounds());

  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  // Negative durations count as 0 (clocks of different threads).
  void Observe(absl::Duration duration);

  struct Snapshot {
    std::vector<double> upper_bounds;
    // cumulative[i]: observations <= upper_bounds[i]; count for +Inf.
    std::vector<int64_t> cumulative;
    int64_t count = 0;
    double sum_seconds = 0;
  };
  Snapshot Read() const;

 private:
  const std::vector<double> upper_bounds_;
  // One per bound, then the +Inf bucket; not cumulative.
  std::unique_ptr<std::atomic<int64_t>[]> buckets_;
  std::atomic<int64_t> sum_nanoseconds_{0};
};

// What the streams of one server measure, shared by every session's Outbox
// (outbox.h) and read by /metrics.
struct StreamLatencies {
  // Real-time frames: when the write started - when the frame was due.
  LatencyHistogram frame_lateness;
  // From the stream's start (the call) to the first frame's write.
  LatencyHistogram time_to_first_frame;
  // From the server reading a StyleUpdate to the write of the first frame
  // generated with it. Not counted: timed updates (StyleUpdate.at_frame, whose
  // wait is the client's choice), updates read while paused, and updates
  // replaced by a later one before any frame was made with them (the later
  // one's clock runs).
  LatencyHistogram style_update_delay;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_LATENCY_HISTOGRAM_H_
