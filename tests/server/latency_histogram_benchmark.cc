// What counting a frame write's latencies costs: one Observe per histogram
// (a frame write makes up to three), from one thread and from several at once
// (every session's writes share the server's histograms).
#include "benchmark/benchmark.h"
#include "server/latency_histogram.h"

namespace stylemotion::server {
namespace {

LatencyHistogram& Shared() {
  static LatencyHistogram* histogram = new LatencyHistogram();
  return *histogram;
}

void BM_LatencyHistogramObserve(benchmark::State& state) {
  LatencyHistogram& histogram = Shared();
  absl::Duration d = absl::Microseconds(1 + state.thread_index());
  for (auto _ : state) {
    histogram.Observe(d);
    d += absl::Microseconds(37);  // walk across the buckets
    if (d > absl::Seconds(6)) d = absl::Microseconds(1);
  }
}
BENCHMARK(BM_LatencyHistogramObserve)->Threads(1)->Threads(2);

}  // namespace
}  // namespace stylemotion::server

BENCHMARK_MAIN();
