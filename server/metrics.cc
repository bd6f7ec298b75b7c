#include "server/metrics.h"

#include "absl/strings/str_cat.h"
#include "absl/time/time.h"

namespace stylemotion::server {
namespace {

// One metric: its HELP and TYPE lines and its value.
void Append(std::string* out,
            const char* name,
            const char* type,
            const char* help,
            double value) {
  absl::StrAppend(out,
                  "# HELP ",
                  name,
                  " ",
                  help,
                  "\n# TYPE ",
                  name,
                  " ",
                  type,
                  "\n",
                  name,
                  " ",
                  value,
                  "\n");
}

}  // namespace

std::string ToPrometheusText(const ServerMetrics& m) {
  const SchedulerStats& s = m.scheduler;
  std::string out;
  Append(&out,
         "stylemotion_serving",
         "gauge",
         "1 while the server accepts sessions, 0 once shutdown has begun",
         m.serving ? 1 : 0);
  Append(&out,
         "stylemotion_sessions_active",
         "gauge",
         "sessions holding a slot",
         s.active_sessions);
  Append(&out,
         "stylemotion_sessions_max",
         "gauge",
         "the session limit (--max_sessions)",
         m.max_sessions);
  Append(&out,
         "stylemotion_sessions_admitted_total",
         "counter",
         "sessions given a slot",
         static_cast<double>(s.sessions_admitted));
  Append(&out,
         "stylemotion_sessions_refused_total",
         "counter",
         "sessions refused at the session limit (RESOURCE_EXHAUSTED)",
         static_cast<double>(s.sessions_refused));
  Append(&out,
         "stylemotion_frames_generated_total",
         "counter",
         "frames generated for streaming sessions",
         static_cast<double>(s.frames_generated));
  Append(&out,
         "stylemotion_generation_seconds_total",
         "counter",
         "wall time the ticks spent stepping sessions (divide by elapsed time "
         "for the share of time generating)",
         absl::ToDoubleSeconds(s.generation_time));
  Append(&out,
         "stylemotion_scheduler_passes_total",
         "counter",
         "scheduler loop passes",
         static_cast<double>(s.passes));
  Append(&out,
         "stylemotion_batches_total",
         "counter",
         "batched steps (one per model shard per tick)",
         static_cast<double>(s.batches));
  Append(&out,
         "stylemotion_scheduler_max_wake_lateness_seconds",
         "gauge",
         "the latest the scheduler has woken for a deadline",
         absl::ToDoubleSeconds(s.max_wake_lateness));
  Append(&out,
         "stylemotion_outbox_max_depth",
         "gauge",
         "the most messages (frames and events, a write in flight included) "
         "any session has had queued for its client",
         s.max_outbox_depth);
  Append(&out,
         "stylemotion_frames_held_back_total",
         "counter",
         "frame periods generation was held back because a client read too "
         "slowly (counted when its session ends)",
         static_cast<double>(s.frames_held_back));
  Append(&out,
         "stylemotion_events_dropped_total",
         "counter",
         "session events dropped because the session's event budget was full; "
         "frames are never dropped (counted when the session ends)",
         static_cast<double>(s.events_dropped));
  Append(&out,
         "stylemotion_bakes_ok_total",
         "counter",
         "Bake requests answered with a clip",
         static_cast<double>(m.bakes_ok));
  Append(&out,
         "stylemotion_bakes_failed_total",
         "counter",
         "Bake requests answered with an error",
         static_cast<double>(m.bakes_failed));
  return out;
}

}  // namespace stylemotion::server
