// The load tester's reports: the text a person reads and the JSON a script
// reads, for one run, a capacity search and a sweep.
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/load_driver.h"
#include "nlohmann/json.hpp"

namespace stylemotion::client::loadtest {

namespace {

using Json = nlohmann::ordered_json;

// Compact; non-finite numbers are written as null and invalid UTF-8 (an
// error message from the server) is replaced rather than thrown on.
std::string Dump(const Json& j) {
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json SummaryJson(const Summary& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"p50", s.p50},
          {"p95", s.p95},     {"p99", s.p99},   {"max", s.max}};
}

Json ReportJson(const Report& r) {
  Json j = {{"server", r.server},
            {"model_id", r.model_id},
            {"model_kind", r.model_kind},
            {"mode", r.mode},
            {"fps", r.fps},
            {"frame_period_seconds", r.fps > 0 ? 1.0 / r.fps : 0},
            {"gibbs_iterations", r.gibbs_iterations},
            {"default_gibbs_iterations", r.default_gibbs_iterations},
            {"sessions", r.sessions},
            {"channels", r.channels},
            {"characters_per_stream", r.characters_per_stream},
            {"streams", r.streams},
            {"styles_per_session", r.styles_per_session},
            {"duration_seconds", r.duration_seconds},
            {"ramp_seconds", r.ramp_seconds},
            {"disconnect_fraction", r.disconnect_fraction},
            {"paused", r.paused},
            {"seed", r.seed},
            {"wall_seconds", r.wall_seconds},
            {"sessions_opened", r.sessions_opened},
            {"sessions_started", r.sessions_started},
            {"client_disconnects", r.client_disconnects},
            {"sessions_closed_ok", r.sessions_closed_ok},
            {"sessions_cancelled_at_end", r.sessions_cancelled_at_end},
            {"error_count", r.error_count()}};
  Json& errors = j["errors"] = Json::object();
  for (const auto& [code, count] : r.errors) errors[code] = count;
  Json& examples = j["error_examples"] = Json::object();
  for (const auto& [code, message] : r.error_examples) {
    examples[code] = message;
  }
  j["frames_delivered"] = r.frames_delivered;
  j["frames_expected"] = r.frames_expected;
  j["frames_missing"] = r.frames_missing;
  j["frames_held_back"] = r.frames_held_back;
  j["backpressure_events"] = r.backpressure_events;
  j["style_updates_sent"] = r.style_updates_sent;
  j["style_updates_acknowledged"] = r.style_updates_acknowledged;
  j["style_update_failures"] = r.style_update_failures;
  j["client_lateness_seconds"] = SummaryJson(r.client_lateness);
  j["server_lateness_seconds"] = SummaryJson(r.server_lateness);
  j["time_to_first_frame_seconds"] = SummaryJson(r.time_to_first_frame);
  j["style_update_latency_seconds"] = SummaryJson(r.style_update_latency);

  // Null where the server process was not measured (no --server_pid).
  const ServerStats& s = r.server_stats;
  auto measured = [&](auto value) { return s.measured ? Json(value) : Json(); };
  j["server_process"] = {
      {"measured", s.measured},
      {"pid", measured(s.pid)},
      {"cores", measured(s.cores)},
      {"cpu_seconds", measured(s.cpu_seconds)},
      {"window_seconds", measured(s.window_seconds)},
      {"cpu_percent_of_one_core", measured(s.cpu_percent_of_one_core)},
      {"cpu_percent_of_all_cores", measured(s.cpu_percent_of_all_cores)},
      {"rss_start_kib", measured(s.rss_start_kib)},
      {"rss_end_kib", measured(s.rss_end_kib)},
      {"rss_peak_kib", measured(s.rss_peak_kib)}};
  j["client_cpu_percent_of_one_core"] = r.client_cpu_percent_of_one_core;
  j["load_average_start"] = r.load_average_start;
  j["load_average_end"] = r.load_average_end;
  std::string reason;
  j["meets_latency_target"] = MeetsLatencyTarget(r, &reason);
  j["latency_target_reason"] = reason;
  return j;
}

std::string Ms(double seconds) {
  return absl::StrFormat("%.1f", seconds * 1e3);
}

std::string SummaryLine(const char* name, const Summary& s) {
  return absl::StrFormat("  %-20s %8s %8s %8s %8s %8s %9d\n", name, Ms(s.mean),
                         Ms(s.p50), Ms(s.p95), Ms(s.p99), Ms(s.max), s.count);
}

}  // namespace

std::string FormatReport(const Report& r) {
  std::string out;
  const std::string what =
      r.characters_per_stream > 1
          ? absl::StrFormat(
                "%d character(s) on %d stream(s) (up to %d a "
                "stream)",
                r.sessions, r.streams, r.characters_per_stream)
          : absl::StrFormat("%d session(s)", r.sessions);
  absl::StrAppendFormat(
      &out,
      "stylemotion-loadtest: %s on %d channel(s) to %s, %.1f s "
      "(ramp %.1f s)%s\n",
      what, r.channels, r.server, r.duration_seconds, r.ramp_seconds,
      r.paused ? ", paused after the first frame" : "");
  absl::StrAppendFormat(
      &out,
      "model: %s (%s), mode %s, %d style(s)/session, gibbs "
      "%s, %.0f fps (period %.1f ms), seed %d\n",
      r.model_id, r.model_kind, r.mode, r.styles_per_session,
      r.gibbs_iterations == 0
          ? absl::StrCat("default (", r.default_gibbs_iterations, ")")
          : absl::StrCat(r.gibbs_iterations),
      r.fps, r.fps > 0 ? 1e3 / r.fps : 0.0, r.seed);
  absl::StrAppendFormat(&out,
                        "sessions: %d opened, %d started, %d closed OK, %d "
                        "client disconnects (%.0f%% planned), %d cancelled at "
                        "end\n",
                        r.sessions_opened, r.sessions_started,
                        r.sessions_closed_ok, r.client_disconnects,
                        r.disconnect_fraction * 100,
                        r.sessions_cancelled_at_end);
  absl::StrAppendFormat(
      &out,
      "frames: %d delivered of %d scheduled (%.1f%%), %d missing, %d held "
      "back (%d backpressure events)\n",
      r.frames_delivered, r.frames_expected,
      r.frames_expected > 0 ? 100.0 * static_cast<double>(r.frames_delivered) /
                                  static_cast<double>(r.frames_expected)
                            : 0.0,
      r.frames_missing, r.frames_held_back, r.backpressure_events);
  absl::StrAppendFormat(&out,
                        "style updates: %d sent, %d acknowledged, %d refused\n",
                        r.style_updates_sent, r.style_updates_acknowledged,
                        r.style_update_failures);
  absl::StrAppendFormat(&out, "  %-20s %8s %8s %8s %8s %8s %9s\n", "(ms)",
                        "mean", "p50", "p95", "p99", "max", "count");
  out += SummaryLine("lateness (client)", r.client_lateness);
  out += SummaryLine("lateness (server)", r.server_lateness);
  out += SummaryLine("time to first frame", r.time_to_first_frame);
  out += SummaryLine("style update to frame", r.style_update_latency);
  if (r.errors.empty()) {
    out += "errors: none\n";
  } else {
    std::vector<std::string> parts;
    for (const auto& [code, count] : r.errors) {
      auto example = r.error_examples.find(code);
      parts.push_back(absl::StrCat(
          code, " x", count,
          example != r.error_examples.end() && !example->second.empty()
              ? absl::StrCat(" (\"", example->second, "\")")
              : ""));
    }
    absl::StrAppend(&out, "errors: ", absl::StrJoin(parts, ", "), "\n");
  }
  const ServerStats& s = r.server_stats;
  if (s.measured) {
    absl::StrAppendFormat(
        &out,
        "server pid %d: CPU %.1f%% of one core (%.1f%% of %d cores) over %.1f "
        "s; RSS %.1f MiB at start, %.1f MiB at end, %.1f MiB peak\n",
        s.pid, s.cpu_percent_of_one_core, s.cpu_percent_of_all_cores, s.cores,
        s.window_seconds, s.rss_start_kib / 1024.0, s.rss_end_kib / 1024.0,
        s.rss_peak_kib / 1024.0);
  } else {
    out += "server CPU/RSS: not measured (pass --server_pid)\n";
  }
  absl::StrAppendFormat(&out,
                        "load tester CPU: %.1f%% of one core; wall %.1f s; "
                        "machine load average %.2f -> %.2f\n",
                        r.client_cpu_percent_of_one_core, r.wall_seconds,
                        r.load_average_start, r.load_average_end);
  std::string reason;
  if (MeetsLatencyTarget(r, &reason)) {
    out += "latency target (p99 client < one frame period, no errors): met\n";
  } else {
    absl::StrAppend(&out, "latency target: missed (", reason, ")\n");
  }
  return out;
}

std::string ReportToJson(const Report& report) {
  return Dump(ReportJson(report));
}

std::string FormatProbe(int probe, const Report& r, bool passed,
                        const std::string& reason) {
  std::string line = absl::StrFormat(
      "probe %d: N=%d%s %s  lateness p50/p95/p99/max client %s/%s/%s/%s ms, "
      "server p99 %s ms; frames %d/%d, held back %d, errors %d",
      probe, r.sessions,
      r.characters_per_stream > 1
          ? absl::StrFormat(" (%d stream(s))", r.streams)
          : std::string(),
      passed ? "PASS" : "FAIL", Ms(r.client_lateness.p50),
      Ms(r.client_lateness.p95), Ms(r.client_lateness.p99),
      Ms(r.client_lateness.max), Ms(r.server_lateness.p99), r.frames_delivered,
      r.frames_expected, r.frames_held_back, r.error_count());
  if (r.server_stats.measured) {
    absl::StrAppendFormat(&line,
                          "; server CPU %.0f%% of one core, RSS %.1f MiB",
                          r.server_stats.cpu_percent_of_one_core,
                          r.server_stats.rss_end_kib / 1024.0);
  }
  // The load test shares the machine with a loopback server: its own CPU is
  // what the server could not use.
  absl::StrAppendFormat(&line, "; client CPU %.0f%%; load avg %.1f",
                        r.client_cpu_percent_of_one_core, r.load_average_end);
  if (!passed) absl::StrAppend(&line, " (", reason, ")");
  return line;
}

std::string FormatCapacityReport(const CapacityReport& c, bool with_probes) {
  std::string out;
  for (size_t i = 0; with_probes && i < c.probes.size(); ++i) {
    absl::StrAppend(&out,
                    FormatProbe(static_cast<int>(i + 1), c.probes[i].report,
                                c.probes[i].passed, c.probes[i].reason),
                    "\n");
  }
  const int per_stream =
      c.probes.empty() ? 1 : c.probes[0].report.characters_per_stream;
  const std::string unit =
      per_stream > 1
          ? absl::StrFormat("character(s), up to %d a stream,", per_stream)
          : "session(s)";
  absl::StrAppendFormat(&out,
                        "capacity: %d %s with p99 client lateness < "
                        "%.1f ms and no errors (probes of %.0f s, cap %d)",
                        c.capacity, unit, c.target_seconds * 1e3,
                        c.probe_seconds, c.max_sessions_cap);
  if (c.reached_cap)
    out += "; reached the cap, the real capacity may be higher";
  if (c.smallest_failing > 0) {
    absl::StrAppendFormat(&out, "; N=%d failed", c.smallest_failing);
  }
  if (c.probes_exhausted)
    out += "; the probe budget ran out before the search ended";
  out += "\n";
  return out;
}

namespace {

Json ProbesJson(const std::vector<CapacityProbe>& probes) {
  Json j = Json::array();
  for (const CapacityProbe& p : probes) {
    j.push_back({{"sessions", p.sessions},
                 {"passed", p.passed},
                 {"reason", p.reason},
                 {"report", ReportJson(p.report)}});
  }
  return j;
}

}  // namespace

std::string SweepToJson(const std::vector<CapacityProbe>& probes,
                        double target_seconds, double probe_seconds) {
  return Dump({{"target_seconds", target_seconds},
               {"probe_seconds", probe_seconds},
               {"probes", ProbesJson(probes)}});
}

std::string CapacityReportToJson(const CapacityReport& c) {
  return Dump({{"target_seconds", c.target_seconds},
               {"capacity", c.capacity},
               {"smallest_failing", c.smallest_failing},
               {"reached_cap", c.reached_cap},
               {"probes_exhausted", c.probes_exhausted},
               {"max_sessions_cap", c.max_sessions_cap},
               {"probe_seconds", c.probe_seconds},
               {"probes", ProbesJson(c.probes)}});
}

}  // namespace stylemotion::client::loadtest
