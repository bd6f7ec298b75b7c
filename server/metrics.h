// The server's counters in the Prometheus text exposition format (version
// 0.0.4), for operators' scrapers: GET /metrics on --metrics_address
// (metrics_http.h). Formatting only; the numbers come from the scheduler and
// the service.
#ifndef STYLEMOTION_SERVER_METRICS_H_
#define STYLEMOTION_SERVER_METRICS_H_

#include <cstdint>
#include <string>

#include "server/latency_histogram.h"
#include "server/scheduler.h"

namespace stylemotion::server {

struct ServerMetrics {
  SchedulerStats scheduler;
  int max_sessions = 0;
  int64_t bakes_ok = 0;
  int64_t bakes_failed = 0;  // any non-OK status, the client's fault or not
  int64_t bakes_refused_headroom = 0;  // of those, for headroom
  bool serving = true;                 // false once shutdown has begun
  int models_hosted = 0;
  int64_t reloads_ok = 0;      // model reloads (SIGHUP) that replaced the set
  int64_t reloads_failed = 0;  // that kept it (the directory was unusable)
  // Model files a reload skipped or kept the old version of (a file that
  // does not load, in a reload that otherwise succeeded).
  int64_t model_files_failed = 0;
  // Session streams open now, opened or not, and refused at --max_streams.
  int streams_open = 0;
  int max_streams = 0;
  int64_t streams_refused = 0;
  // Plaintext connections the connection guard closed (too many stream
  // resets, not HTTP/2).
  int64_t connections_refused = 0;
  // TLS reloads (SIGHUP) that took the files, and that kept the ones in use
  // (a file failed its checks); both 0 for a plaintext server.
  int64_t tls_reloads_ok = 0;
  int64_t tls_reloads_failed = 0;
  // When the certificate served to new connections expires (Unix seconds);
  // 0: plaintext, and the gauge is left out (an expiry alert must not fire).
  int64_t tls_certificate_expiry_unix_seconds = 0;
  // StreamLatencies (latency_histogram.h), read at the scrape.
  LatencyHistogram::Snapshot frame_lateness;
  LatencyHistogram::Snapshot time_to_first_frame;
  LatencyHistogram::Snapshot style_update_delay;
};

std::string ToPrometheusText(const ServerMetrics& metrics);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_METRICS_H_
