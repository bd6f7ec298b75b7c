#include "server/metrics.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"

namespace stylemotion::server {
namespace {

// A sample's value: integers exactly (a counter past a million must still
// move by one), seconds to the nanosecond at any magnitude, without trailing
// zeros ("1.5", "0.00025").
std::string Value(int64_t count) { return absl::StrCat(count); }
std::string Value(double seconds) {
  std::string text = absl::StrFormat("%.9f", seconds);
  text.erase(text.find_last_not_of('0') + 1);
  if (text.back() == '.') text.pop_back();
  return text;
}

void AppendHeader(std::string* out, absl::string_view name,
                  absl::string_view type, absl::string_view help) {
  absl::StrAppend(out, "# HELP ", name, " ", help, "\n# TYPE ", name, " ", type,
                  "\n");
}

// One metric: its HELP and TYPE lines and its value.
template <typename T>
void Append(std::string* out, absl::string_view name, absl::string_view type,
            absl::string_view help, T value) {
  AppendHeader(out, name, type, help);
  absl::StrAppend(out, name, " ", Value(value), "\n");
}

// A histogram: cumulative buckets by upper bound, +Inf, sum and count.
void AppendHistogram(std::string* out, absl::string_view name,
                     absl::string_view help,
                     const LatencyHistogram::Snapshot& h) {
  AppendHeader(out, name, "histogram", help);
  for (size_t i = 0; i < h.upper_bounds.size(); ++i) {
    absl::StrAppend(out, name, "_bucket{le=\"", Value(h.upper_bounds[i]),
                    "\"} ", Value(h.cumulative[i]), "\n");
  }
  absl::StrAppend(out, name, "_bucket{le=\"+Inf\"} ", Value(h.count), "\n");
  absl::StrAppend(out, name, "_sum ", Value(h.sum_seconds), "\n");
  absl::StrAppend(out, name, "_count ", Value(h.count), "\n");
}

// A label value in the text format: backslash, quote and newline escaped.
std::string LabelValue(absl::string_view value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') out.push_back('\\');
    if (c == '\n') {
      out += "\\n";
    } else {
      out.push_back(c);
    }
  }
  return out;
}

// One metric with a sample per tenant and model.
void AppendByTenantModel(std::string* out, absl::string_view name,
                         absl::string_view type, absl::string_view help,
                         const TenantModelStats& stats,
                         int64_t TenantModelCounts::*count) {
  AppendHeader(out, name, type, help);
  for (const auto& [key, counts] : stats) {
    absl::StrAppend(out, name, "{tenant=\"", LabelValue(key.first),
                    "\",model=\"", LabelValue(key.second), "\"} ",
                    Value(counts.*count), "\n");
  }
}

void AppendTenantModelMetrics(std::string* out, const TenantModelStats& s) {
  AppendByTenantModel(out, "stylemotion_tenant_sessions_active", "gauge",
                      "sessions holding a slot, by tenant (\"\" without "
                      "bearer tokens) and model",
                      s, &TenantModelCounts::active);
  AppendByTenantModel(out, "stylemotion_tenant_sessions_admitted_total",
                      "counter", "sessions given a slot, by tenant and model",
                      s, &TenantModelCounts::admitted);
  AppendByTenantModel(out, "stylemotion_tenant_frames_generated_total",
                      "counter",
                      "frames generated for streaming sessions, by tenant and "
                      "model",
                      s, &TenantModelCounts::frames);
}

}  // namespace

std::string ToPrometheusText(const ServerMetrics& m) {
  const SchedulerStats& s = m.scheduler;
  std::string out;
  Append(&out, "stylemotion_serving", "gauge",
         "1 while the server accepts sessions, 0 once shutdown has begun",
         int64_t{m.serving ? 1 : 0});
  Append(&out, "stylemotion_sessions_active", "gauge",
         "sessions holding a slot", int64_t{s.active_sessions});
  Append(&out, "stylemotion_sessions_max", "gauge",
         "the session limit (--max_sessions)", int64_t{m.max_sessions});
  Append(&out, "stylemotion_sessions_refused_headroom_total", "counter",
         "sessions refused because the measured step time left no room in "
         "the tick (--admission_target)",
         s.sessions_refused_headroom);
  Append(&out, "stylemotion_tick_load_fraction", "gauge",
         "the fraction of the tick the real-time sessions' steps take, "
         "by the latest measurement",
         s.tick_fraction);
  Append(&out, "stylemotion_admission_target", "gauge",
         "the tick fraction up to which sessions are admitted "
         "(--admission_target; 0: off)",
         s.admission_target);
  Append(&out, "stylemotion_session_streams_open", "gauge",
         "Session streams open, opened or not", int64_t{m.streams_open});
  Append(&out, "stylemotion_session_streams_max", "gauge",
         "the stream limit (--max_streams)", int64_t{m.max_streams});
  Append(&out, "stylemotion_session_streams_refused_total", "counter",
         "Session streams refused at --max_streams", m.streams_refused);
  Append(&out, "stylemotion_connections_refused_total", "counter",
         "connections closed with GOAWAY for too many stream resets a second "
         "(--max_stream_resets_per_second) or for not speaking HTTP/2",
         m.connections_refused);
  Append(&out, "stylemotion_sessions_admitted_total", "counter",
         "sessions given a slot", s.sessions_admitted);
  Append(&out, "stylemotion_sessions_refused_total", "counter",
         "sessions refused at the session limit (RESOURCE_EXHAUSTED)",
         s.sessions_refused);
  Append(&out, "stylemotion_frames_generated_total", "counter",
         "frames generated for streaming sessions", s.frames_generated);
  AppendTenantModelMetrics(&out, s.by_tenant_model);
  Append(&out, "stylemotion_generation_seconds_total", "counter",
         "wall time the ticks spent stepping sessions (divide by elapsed time "
         "for the share of time generating)",
         absl::ToDoubleSeconds(s.generation_time));
  Append(&out, "stylemotion_scheduler_passes_total", "counter",
         "scheduler loop passes", s.passes);
  Append(&out, "stylemotion_batches_total", "counter",
         "batched steps (one per model shard per tick)", s.batches);
  Append(&out, "stylemotion_scheduler_max_wake_lateness_seconds", "gauge",
         "the latest the scheduler has woken for a deadline",
         absl::ToDoubleSeconds(s.max_wake_lateness));
  Append(&out, "stylemotion_outbox_max_depth", "gauge",
         "the most messages (frames and events, a write in flight included) "
         "any session has had queued for its client",
         int64_t{s.max_outbox_depth});
  Append(&out, "stylemotion_frames_held_back_total", "counter",
         "frame periods generation was held back because a client read too "
         "slowly (counted when its session ends)",
         s.frames_held_back);
  Append(&out, "stylemotion_events_dropped_total", "counter",
         "session events dropped because the session's event budget was full; "
         "frames are never dropped (counted when the session ends)",
         s.events_dropped);
  Append(&out, "stylemotion_bakes_ok_total", "counter",
         "Bake requests answered with a clip", m.bakes_ok);
  Append(&out, "stylemotion_bakes_failed_total", "counter",
         "Bake requests answered with an error", m.bakes_failed);
  Append(&out, "stylemotion_bakes_refused_headroom_total", "counter",
         "Bake requests refused because the real-time sessions left no "
         "core for them (--admission_target)",
         m.bakes_refused_headroom);
  Append(&out, "stylemotion_models_hosted", "gauge",
         "models offered to new sessions", int64_t{m.models_hosted});
  Append(&out, "stylemotion_model_reloads_ok_total", "counter",
         "model reloads (SIGHUP) that hosted the directory's models",
         m.reloads_ok);
  Append(&out, "stylemotion_model_reloads_failed_total", "counter",
         "model reloads that kept the hosted models: the models_dir was gone "
         "or held nothing loadable",
         m.reloads_failed);
  Append(&out, "stylemotion_model_files_failed_total", "counter",
         "model files a reload skipped or kept the previous version of: the "
         "file did not load",
         m.model_files_failed);
  Append(&out, "stylemotion_tls_reloads_ok_total", "counter",
         "TLS reloads (SIGHUP) whose files passed the checks and serve new "
         "handshakes",
         m.tls_reloads_ok);
  Append(&out, "stylemotion_tls_reloads_failed_total", "counter",
         "TLS reloads that kept the certificate in use: a file was missing or "
         "failed its checks",
         m.tls_reloads_failed);
  if (m.tls_certificate_expiry_unix_seconds > 0) {
    Append(&out, "stylemotion_tls_certificate_expiry_timestamp_seconds",
           "gauge",
           "when the certificate served to new connections expires (Unix "
           "time; alert on it minus time())",
           m.tls_certificate_expiry_unix_seconds);
  }
  AppendHistogram(&out, "stylemotion_step_seconds",
                  "wall time of each scheduler pass's batched step of every "
                  "due session (all generation threads)",
                  s.step_seconds);
  AppendHistogram(&out, "stylemotion_frame_lateness_seconds",
                  "real-time frames: when the write started minus when the "
                  "frame was due",
                  m.frame_lateness);
  AppendHistogram(&out, "stylemotion_time_to_first_frame_seconds",
                  "from a Session call's start to the write of its first frame",
                  m.time_to_first_frame);
  AppendHistogram(&out, "stylemotion_style_update_delay_seconds",
                  "from reading a StyleUpdate to the write of the first frame "
                  "generated with it (lookahead_frames periods and the frames "
                  "queued for a slow reader included; timed updates and "
                  "updates read while paused are not counted)",
                  m.style_update_delay);
  return out;
}

}  // namespace stylemotion::server
