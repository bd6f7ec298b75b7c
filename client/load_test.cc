#include "client/load_test.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "client/client.h"
#include "client/style_schedule.h"
#include "client/types.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/channel_arguments.h"
#include "models/base/status_macros.h"
#include "nlohmann/json.hpp"

namespace stylemotion::client::loadtest {
namespace {

constexpr char kLoopbackRule[] =
    "the load tester only connects to loopback: host:port with host "
    "127.0.0.0/8, localhost or [::1]";

absl::Status TargetError(std::string_view target, std::string_view why) {
  return absl::InvalidArgumentError(absl::StrCat("Options::server = \"",
                                                 std::string(target),
                                                 "\": ",
                                                 std::string(why),
                                                 "; ",
                                                 kLoopbackRule));
}

absl::Status OptionError(const std::string& field,
                         const std::string& value,
                         const std::string& rule) {
  return absl::InvalidArgumentError(absl::StrCat("Invalid configuration. ",
                                                 field,
                                                 " = ",
                                                 value,
                                                 ". Violated constraint: ",
                                                 rule));
}

std::string Seconds(absl::Duration d) {
  return absl::StrCat(absl::ToDoubleSeconds(d), " s");
}

// ---------------------------------------------------------------------------
// /proc readers.

struct ProcSample {
  double cpu_seconds = 0;  // utime + stime
  absl::Time when;
};

std::optional<ProcSample> ReadProcStat(int pid) {
  std::ifstream in(absl::StrCat("/proc/", pid, "/stat"));
  if (!in) return std::nullopt;
  std::string line;
  std::getline(in, line);
  // Field 2 (comm) may contain spaces: the fields after it follow the last ')'.
  const size_t close = line.rfind(')');
  if (close == std::string::npos) return std::nullopt;
  std::vector<std::string> fields = absl::StrSplit(
      line.substr(close + 1), absl::ByAnyChar(" \t"), absl::SkipEmpty());
  // fields[0] is field 3 (state); utime and stime are fields 14 and 15.
  if (fields.size() < 13) return std::nullopt;
  int64_t utime = 0;
  int64_t stime = 0;
  if (!absl::SimpleAtoi(fields[11], &utime) ||
      !absl::SimpleAtoi(fields[12], &stime)) {
    return std::nullopt;
  }
  const long ticks = sysconf(_SC_CLK_TCK);
  ProcSample sample;
  sample.cpu_seconds =
      static_cast<double>(utime + stime) / static_cast<double>(ticks);
  sample.when = absl::Now();
  return sample;
}

// VmRSS in KiB, 0 when unreadable.
int64_t ReadRssKib(int pid) {
  std::ifstream in(absl::StrCat("/proc/", pid, "/status"));
  std::string line;
  while (std::getline(in, line)) {
    if (absl::StartsWith(line, "VmRSS:")) {
      std::vector<std::string> parts = absl::StrSplit(
          line.substr(6), absl::ByAnyChar(" \t"), absl::SkipEmpty());
      int64_t kib = 0;
      if (!parts.empty() && absl::SimpleAtoi(parts[0], &kib)) return kib;
    }
  }
  return 0;
}

double LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double load = 0;
  in >> load;
  return load;
}

double ProcessCpuSeconds() {
  rusage usage = {};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec +
                                    usage.ru_stime.tv_usec);
}

// ---------------------------------------------------------------------------
// One session of a run.

struct SessionRun {
  int index = 0;
  int channel = 0;
  absl::Time planned_open;
  std::optional<absl::Time> disconnect_at;
  absl::Time next_style = absl::InfiniteFuture();
  // End of the time it was meant to stream (disconnect or end of the run).
  absl::Time stream_end;

  // Driver thread only.
  bool opened = false;
  bool ended = false;
  bool paused = false;
  bool cancelled_on_purpose = false;
  bool cancelled_at_end = false;
  std::optional<absl::Status> open_error;
  absl::Status final_status;

  // Written by the callbacks (gRPC threads), read by the driver.
  mutable absl::Mutex mu;
  absl::Time open_time ABSL_GUARDED_BY(mu);
  bool got_first ABSL_GUARDED_BY(mu) = false;
  absl::Time first_arrival ABSL_GUARDED_BY(mu);
  // Earliest estimate of when the schedule began, relative to first_arrival:
  // min over frames of (arrival - first_arrival - index / fps - lateness).
  double origin ABSL_GUARDED_BY(mu) = 0;
  uint64_t next_index ABSL_GUARDED_BY(mu) = 0;
  int64_t frames ABSL_GUARDED_BY(mu) = 0;
  int64_t missing ABSL_GUARDED_BY(mu) = 0;
  // arrival - first_arrival - index / fps, per frame.
  std::vector<double> offsets ABSL_GUARDED_BY(mu);
  std::vector<double> server_lateness ABSL_GUARDED_BY(mu);
  int64_t held_back ABSL_GUARDED_BY(mu) = 0;
  int64_t backpressure_events ABSL_GUARDED_BY(mu) = 0;
  int64_t style_acks ABSL_GUARDED_BY(mu) = 0;

  // Last, so it is destroyed (cancelled and awaited) before the fields its
  // callbacks touch.
  std::unique_ptr<LiveSession> session;

  void OnFrame(const v1::Frame& frame, double fps) ABSL_LOCKS_EXCLUDED(mu) {
    const absl::Time now = absl::Now();
    const double scheduled = static_cast<double>(frame.index()) / fps;
    absl::MutexLock lock(&mu);
    if (!got_first) {
      got_first = true;
      first_arrival = now;
      origin = std::numeric_limits<double>::infinity();
    }
    if (frame.index() > next_index) {
      missing += static_cast<int64_t>(frame.index() - next_index);
    }
    next_index = frame.index() + 1;
    ++frames;
    const double offset =
        absl::ToDoubleSeconds(now - first_arrival) - scheduled;
    offsets.push_back(offset);
    origin = std::min(origin, offset - frame.lateness_seconds());
    server_lateness.push_back(frame.lateness_seconds());
  }

  void OnEvent(const v1::SessionEvent& event) ABSL_LOCKS_EXCLUDED(mu) {
    absl::MutexLock lock(&mu);
    switch (event.kind()) {
      case v1::SessionEvent::KIND_BACKPRESSURE:
        ++backpressure_events;
        held_back = std::max<int64_t>(
            held_back, static_cast<int64_t>(event.frames_held_back()));
        break;
      case v1::SessionEvent::KIND_STYLE_UPDATED:
        ++style_acks;
        break;
      default:
        break;
    }
  }
};

StyleWeights RandomStyle(const std::vector<std::string>& styles,
                         int styles_per_session,
                         std::mt19937_64& rng) {
  std::vector<int> order(styles.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  StyleWeights weights;
  if (styles_per_session <= 1 || styles.size() < 2) {
    weights[styles[order[0]]] = 1.0f;
    return weights;
  }
  std::uniform_real_distribution<double> split(0.2, 0.8);
  const float w = static_cast<float>(split(rng));
  weights[styles[order[0]]] = w;
  weights[styles[order[1]]] = 1.0f - w;
  return weights;
}

absl::Duration Uniform(std::mt19937_64& rng,
                       absl::Duration lo,
                       absl::Duration hi) {
  std::uniform_real_distribution<double> u(absl::ToDoubleSeconds(lo),
                                           absl::ToDoubleSeconds(hi));
  return absl::Seconds(u(rng));
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           int index) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  // A channel of its own (its own TCP connection), not a shared subchannel.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetInt("stylemotion.loadtest.channel", index);
  return grpc::CreateCustomChannel(
      target, grpc::InsecureChannelCredentials(), args);
}

// ---------------------------------------------------------------------------
// JSON reports.

using Json = nlohmann::ordered_json;

// Compact; non-finite numbers are written as null and invalid UTF-8 (an
// error message from the server) is replaced rather than thrown on.
std::string Dump(const Json& j) {
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json SummaryJson(const Summary& s) {
  return {{"count", s.count},
          {"mean", s.mean},
          {"p50", s.p50},
          {"p95", s.p95},
          {"p99", s.p99},
          {"max", s.max}};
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
  return absl::StrFormat("  %-20s %8s %8s %8s %8s %8s %9d\n",
                         name,
                         Ms(s.mean),
                         Ms(s.p50),
                         Ms(s.p95),
                         Ms(s.p99),
                         Ms(s.max),
                         s.count);
}

}  // namespace

// ---------------------------------------------------------------------------

absl::Status ValidateLoopbackTarget(std::string_view target) {
  std::string rest(target);
  for (const char* scheme : {"dns:///", "ipv4:", "ipv6:"}) {
    if (absl::StartsWith(rest, scheme)) {
      rest = rest.substr(std::string(scheme).size());
      break;
    }
  }
  if (rest.empty()) return TargetError(target, "empty");
  if (absl::StrContains(rest, "/") || absl::StrContains(rest, ",")) {
    return TargetError(target, "not a single host:port");
  }
  std::string host;
  std::string port;
  if (rest[0] == '[') {
    const size_t close = rest.find(']');
    if (close == std::string::npos) {
      return TargetError(target, "unterminated '['");
    }
    host = rest.substr(1, close - 1);
    if (close + 1 >= rest.size() || rest[close + 1] != ':') {
      return TargetError(target, "no port after the IPv6 address");
    }
    port = rest.substr(close + 2);
    in6_addr addr = {};
    if (inet_pton(AF_INET6, host.c_str(), &addr) != 1) {
      return TargetError(target, "not an IPv6 address inside [...]");
    }
    if (!IN6_IS_ADDR_LOOPBACK(&addr)) {
      return TargetError(target, "IPv6 host is not ::1");
    }
  } else {
    const size_t colon = rest.rfind(':');
    if (colon == std::string::npos) return TargetError(target, "no port");
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
    if (host.empty()) return TargetError(target, "no host");
    if (absl::StrContains(host, ":")) {
      return TargetError(target, "IPv6 addresses need brackets ([::1]:port)");
    }
    if (absl::AsciiStrToLower(host) != "localhost") {
      in_addr addr = {};
      if (inet_pton(AF_INET, host.c_str(), &addr) != 1) {
        return TargetError(target,
                           "host is neither localhost nor a dotted IPv4 "
                           "address");
      }
      if ((ntohl(addr.s_addr) >> 24) != 127) {
        return TargetError(target, "IPv4 host is outside 127.0.0.0/8");
      }
    }
  }
  int port_number = 0;
  if (port.empty() || !std::all_of(port.begin(), port.end(), ::isdigit) ||
      !absl::SimpleAtoi(port, &port_number) || port_number < 1 ||
      port_number > 65535) {
    return TargetError(target, "port must be a number in [1, 65535]");
  }
  return absl::OkStatus();
}

absl::Status Validate(const Options& o) {
  RETURN_IF_ERROR(ValidateLoopbackTarget(o.server));
  if (o.model_id.empty()) {
    return OptionError("Options::model_id", "\"\"", "must be set");
  }
  if (o.mode != v1::INTERPOLATION_MODE_MULTI_PATH &&
      o.mode != v1::INTERPOLATION_MODE_STYLE_LABEL) {
    return OptionError("Options::mode",
                       absl::StrCat(static_cast<int>(o.mode)),
                       "multipath or label");
  }
  if (o.sessions < 1 || o.sessions > kMaxSessions) {
    return OptionError("Options::sessions",
                       absl::StrCat(o.sessions),
                       absl::StrCat("in [1, ", kMaxSessions, "]"));
  }
  if (o.channels < 1 || o.channels > kMaxChannels) {
    return OptionError("Options::channels",
                       absl::StrCat(o.channels),
                       absl::StrCat("in [1, ", kMaxChannels, "]"));
  }
  if (o.duration <= absl::ZeroDuration() || o.duration > kMaxDuration) {
    return OptionError("Options::duration",
                       Seconds(o.duration),
                       absl::StrCat("in (0, ", Seconds(kMaxDuration), "]"));
  }
  if (o.ramp < absl::ZeroDuration() || o.ramp >= o.duration) {
    return OptionError(
        "Options::ramp",
        Seconds(o.ramp),
        absl::StrCat("in [0, duration = ", Seconds(o.duration), ")"));
  }
  if (o.styles_per_session != 1 && o.styles_per_session != 2) {
    return OptionError("Options::styles_per_session",
                       absl::StrCat(o.styles_per_session),
                       "1 or 2");
  }
  if (o.gibbs_iterations < 0 || o.gibbs_iterations > 100000) {
    return OptionError("Options::gibbs_iterations",
                       absl::StrCat(o.gibbs_iterations),
                       "in [0, 100000] (0: the model's default)");
  }
  if (o.style_interval < absl::ZeroDuration() ||
      (o.style_interval > absl::ZeroDuration() &&
       o.style_interval < absl::Milliseconds(100)) ||
      o.style_interval > kMaxDuration) {
    return OptionError("Options::style_interval",
                       Seconds(o.style_interval),
                       "0 (no updates) or in [0.1 s, 600 s]");
  }
  if (o.max_transition < absl::ZeroDuration() ||
      o.max_transition > absl::Seconds(60)) {
    return OptionError(
        "Options::max_transition", Seconds(o.max_transition), "in [0, 60 s]");
  }
  if (!(o.disconnect_fraction >= 0 && o.disconnect_fraction <= 1)) {
    return OptionError("Options::disconnect_fraction",
                       absl::StrCat(o.disconnect_fraction),
                       "in [0, 1]");
  }
  if (o.server_pid < 0) {
    return OptionError("Options::server_pid",
                       absl::StrCat(o.server_pid),
                       ">= 0 (0: do not measure the server)");
  }
  if (o.end_grace < absl::ZeroDuration() || o.end_grace > absl::Seconds(60)) {
    return OptionError(
        "Options::end_grace", Seconds(o.end_grace), "in [0, 60 s]");
  }
  if (o.connect_timeout <= absl::ZeroDuration() ||
      o.connect_timeout > absl::Seconds(120)) {
    return OptionError("Options::connect_timeout",
                       Seconds(o.connect_timeout),
                       "in (0, 120 s]");
  }
  return absl::OkStatus();
}

double Percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const double n = static_cast<double>(sorted.size());
  // Nearest rank: ceil(p / 100 * n), 1-based, clamped to [1, n].
  double rank = std::ceil(p / 100.0 * n - 1e-9);
  rank = std::clamp(rank, 1.0, n);
  return sorted[static_cast<size_t>(rank) - 1];
}

Summary Summarize(std::vector<double> samples) {
  Summary s;
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  s.count = static_cast<int64_t>(samples.size());
  double sum = 0;
  for (const double v : samples) sum += v;
  s.mean = sum / static_cast<double>(samples.size());
  s.p50 = Percentile(samples, 50);
  s.p95 = Percentile(samples, 95);
  s.p99 = Percentile(samples, 99);
  s.max = samples.back();
  return s;
}

int64_t Report::error_count() const {
  int64_t n = 0;
  for (const auto& [code, count] : errors) n += count;
  return n;
}

bool MeetsLatencyTarget(const Report& report, std::string* reason) {
  std::string why;
  const double period = report.fps > 0 ? 1.0 / report.fps : 0;
  if (report.error_count() > 0) {
    std::vector<std::string> parts;
    for (const auto& [code, count] : report.errors) {
      parts.push_back(absl::StrCat(code, " x", count));
    }
    why = absl::StrCat("errors: ", absl::StrJoin(parts, ", "));
  } else if (report.frames_delivered == 0) {
    why = "no frames delivered";
  } else if (report.frames_expected > 0 &&
             report.frames_delivered < 0.95 * report.frames_expected) {
    // Lateness is measured on the frames that came: a server that stalls
    // delivers few frames, none of them late.
    why = absl::StrFormat(
        "only %d of %d expected frames arrived (%.1f%%; at least 95%% needed)",
        report.frames_delivered,
        report.frames_expected,
        100.0 * report.frames_delivered / report.frames_expected);
  } else if (!(report.client_lateness.p99 < period)) {
    why = absl::StrFormat(
        "p99 client lateness %.1f ms >= one frame period "
        "%.1f ms",
        report.client_lateness.p99 * 1e3,
        period * 1e3);
  }
  if (reason != nullptr) *reason = why;
  return why.empty();
}

absl::StatusOr<Report> Run(const Options& options) {
  RETURN_IF_ERROR(Validate(options));

  // Channels, and the model.
  std::vector<std::unique_ptr<StyleMotionClient>> clients;
  for (int c = 0; c < options.channels; ++c) {
    ClientOptions client_options;
    client_options.rpc_timeout = options.connect_timeout;
    clients.push_back(std::make_unique<StyleMotionClient>(
        MakeChannel(options.server, c), client_options));
  }
  for (int c = 0; c < options.channels; ++c) {
    if (!clients[c]->WaitForConnected(options.connect_timeout)) {
      return absl::UnavailableError(
          absl::StrCat("cannot connect to ",
                       options.server,
                       " (channel ",
                       c,
                       ") within ",
                       absl::FormatDuration(options.connect_timeout),
                       "; is stylemotion-server running there?"));
    }
  }
  absl::StatusOr<v1::ModelInfo> model =
      clients[0]->DescribeModel(options.model_id);
  if (!model.ok()) {
    return absl::Status(model.status().code(),
                        absl::StrCat("DescribeModel(\"",
                                     options.model_id,
                                     "\"): ",
                                     std::string(model.status().message())));
  }
  if (std::find(model->modes().begin(), model->modes().end(), options.mode) ==
      model->modes().end()) {
    return absl::InvalidArgumentError(
        absl::StrCat("model ",
                     options.model_id,
                     " does not support mode ",
                     InterpolationModeToString(options.mode)));
  }
  const std::vector<std::string> styles(model->styles().begin(),
                                        model->styles().end());
  if (styles.empty()) {
    return absl::FailedPreconditionError(
        absl::StrCat("model ", options.model_id, " lists no styles"));
  }
  if (static_cast<int>(styles.size()) < options.styles_per_session) {
    return absl::InvalidArgumentError(absl::StrCat("styles_per_session = ",
                                                   options.styles_per_session,
                                                   " but model ",
                                                   options.model_id,
                                                   " has ",
                                                   styles.size(),
                                                   " style(s)"));
  }
  const double fps = model->fps();
  if (!(fps > 0)) {
    return absl::FailedPreconditionError(
        absl::StrCat("model ", options.model_id, " reports fps ", fps));
  }

  Report report;
  report.server = options.server;
  report.model_id = options.model_id;
  report.model_kind = ModelKindToString(model->kind());
  report.mode = InterpolationModeToString(options.mode);
  report.fps = fps;
  report.gibbs_iterations = options.gibbs_iterations;
  report.default_gibbs_iterations = model->default_gibbs_iterations();
  report.sessions = options.sessions;
  report.channels = options.channels;
  report.styles_per_session = options.styles_per_session;
  report.duration_seconds = absl::ToDoubleSeconds(options.duration);
  report.ramp_seconds = absl::ToDoubleSeconds(options.ramp);
  report.disconnect_fraction = options.disconnect_fraction;
  report.paused = options.pause_sessions;
  report.seed = options.seed;

  // The server process, before anything opens.
  ServerStats& server = report.server_stats;
  std::optional<ProcSample> cpu_start;
  if (options.server_pid > 0) {
    cpu_start = ReadProcStat(options.server_pid);
    if (!cpu_start.has_value()) {
      return absl::NotFoundError(
          absl::StrCat("Options::server_pid = ",
                       options.server_pid,
                       ": cannot read /proc/",
                       options.server_pid,
                       "/stat (no such process on this machine?)"));
    }
    server.pid = options.server_pid;
    server.cores = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
    server.rss_start_kib = ReadRssKib(options.server_pid);
    server.rss_peak_kib = server.rss_start_kib;
  }

  // The plan: open times, style vectors, disconnects.
  std::mt19937_64 rng(options.seed);
  const absl::Time start = absl::Now();
  const absl::Time window_end = start + options.duration;
  const int n = options.sessions;
  std::vector<std::unique_ptr<SessionRun>> runs;
  std::vector<StyleWeights> initial_styles;
  for (int i = 0; i < n; ++i) {
    auto run = std::make_unique<SessionRun>();
    run->index = i;
    run->channel = i % options.channels;
    run->planned_open = start + options.ramp * i / n;
    run->stream_end = window_end;
    runs.push_back(std::move(run));
    initial_styles.push_back(
        RandomStyle(styles, options.styles_per_session, rng));
  }
  if (!options.pause_sessions && options.disconnect_fraction > 0) {
    const int disconnects =
        static_cast<int>(std::lround(options.disconnect_fraction * n));
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    std::uniform_real_distribution<double> when(0.1, 0.9);
    for (int k = 0; k < disconnects; ++k) {
      SessionRun& run = *runs[order[k]];
      run.disconnect_at =
          run.planned_open + (window_end - run.planned_open) * when(rng);
      run.stream_end = *run.disconnect_at;
    }
  }
  auto next_style_interval = [&]() {
    return Uniform(
        rng, options.style_interval * 0.5, options.style_interval * 1.5);
  };
  const bool style_updates =
      !options.pause_sessions && options.style_interval > absl::ZeroDuration();

  const double client_cpu_start = ProcessCpuSeconds();
  report.load_average_start = LoadAverage();
  absl::Time next_rss_sample = start + absl::Seconds(1);

  // The driver loop: opens, style updates, disconnects, pauses, RSS samples.
  while (true) {
    const absl::Time now = absl::Now();
    if (now >= window_end) break;
    absl::Time wake = window_end;
    for (auto& run_ptr : runs) {
      SessionRun& run = *run_ptr;
      if (!run.opened) {
        if (now < run.planned_open) {
          wake = std::min(wake, run.planned_open);
          continue;
        }
        LiveSession::Options session_options;
        session_options.model_id = options.model_id;
        session_options.style = initial_styles[run.index];
        session_options.mode = options.mode;
        session_options.pacing = v1::PACING_REAL_TIME;
        session_options.rng_seed = rng();
        session_options.gibbs_iterations = options.gibbs_iterations;
        SessionRun* r = &run;
        session_options.on_frame = [r, fps](const v1::Frame& frame) {
          r->OnFrame(frame, fps);
        };
        session_options.on_event = [r](const v1::SessionEvent& event) {
          r->OnEvent(event);
        };
        {
          absl::MutexLock lock(&run.mu);
          run.open_time = absl::Now();
        }
        run.opened = true;
        ++report.sessions_opened;
        absl::StatusOr<std::unique_ptr<LiveSession>> session =
            clients[run.channel]->OpenSession(std::move(session_options));
        if (!session.ok()) {
          run.open_error = session.status();
          run.ended = true;
          continue;
        }
        run.session = *std::move(session);
        if (style_updates) run.next_style = now + next_style_interval();
      }
      if (run.ended) continue;
      if (run.session->AwaitFor(absl::ZeroDuration()).has_value()) {
        run.ended = true;  // ended early (an error, or the frame limit)
        continue;
      }
      if (options.pause_sessions) {
        if (!run.paused) {
          bool got_first = false;
          {
            absl::MutexLock lock(&run.mu);
            got_first = run.got_first;
          }
          if (got_first) {
            run.paused = run.session->Pause().ok();
          } else {
            wake = std::min(wake, now + absl::Milliseconds(10));
          }
        }
        continue;
      }
      if (run.disconnect_at.has_value()) {
        if (now >= *run.disconnect_at) {
          run.cancelled_on_purpose = true;
          run.session->Cancel();
          run.ended = true;
          continue;
        }
        wake = std::min(wake, *run.disconnect_at);
      }
      if (now >= run.next_style) {
        const StyleWeights weights =
            RandomStyle(styles, options.styles_per_session, rng);
        const absl::Duration transition =
            Uniform(rng, absl::ZeroDuration(), options.max_transition);
        const absl::Status sent = run.session->SetStyle(weights, transition);
        if (sent.ok()) {
          ++report.style_updates_sent;
        } else if (!run.session->AwaitFor(absl::ZeroDuration()).has_value()) {
          ++report.style_update_failures;
        }
        run.next_style = now + next_style_interval();
      }
      wake = std::min(wake, run.next_style);
    }
    if (server.pid > 0 && now >= next_rss_sample) {
      server.rss_peak_kib =
          std::max(server.rss_peak_kib, ReadRssKib(server.pid));
      next_rss_sample = now + absl::Seconds(1);
    }
    if (server.pid > 0) wake = std::min(wake, next_rss_sample);
    const absl::Duration sleep = wake - absl::Now();
    if (sleep > absl::ZeroDuration()) absl::SleepFor(sleep);
  }

  // The end of the measured window.
  const absl::Time end = absl::Now();
  if (server.pid > 0) {
    std::optional<ProcSample> cpu_end = ReadProcStat(server.pid);
    server.rss_end_kib = ReadRssKib(server.pid);
    server.rss_peak_kib = std::max(server.rss_peak_kib, server.rss_end_kib);
    if (cpu_end.has_value()) {
      server.measured = true;
      server.cpu_seconds = cpu_end->cpu_seconds - cpu_start->cpu_seconds;
      server.window_seconds =
          absl::ToDoubleSeconds(cpu_end->when - cpu_start->when);
      if (server.window_seconds > 0) {
        server.cpu_percent_of_one_core =
            100.0 * server.cpu_seconds / server.window_seconds;
        server.cpu_percent_of_all_cores =
            server.cpu_percent_of_one_core / std::max(1, server.cores);
      }
    }
  }
  const double client_cpu = ProcessCpuSeconds() - client_cpu_start;
  report.load_average_end = LoadAverage();
  report.client_cpu_percent_of_one_core =
      100.0 * client_cpu / std::max(1e-9, absl::ToDoubleSeconds(end - start));

  // Close what is still running, then cancel what does not end in time.
  for (auto& run : runs) {
    if (run->opened && !run->ended) run->session->Close().IgnoreError();
  }
  const absl::Time grace_end = absl::Now() + options.end_grace;
  for (auto& run : runs) {
    if (!run->session) continue;
    const absl::Duration left =
        std::max(absl::ZeroDuration(), grace_end - absl::Now());
    if (!run->session->AwaitFor(left).has_value()) {
      run->cancelled_at_end = true;
      run->session->Cancel();
    }
  }
  for (auto& run : runs) {
    if (run->session) run->final_status = run->session->Await();
  }
  report.wall_seconds = absl::ToDoubleSeconds(absl::Now() - start);

  // Tally.
  std::vector<double> client_lateness;
  std::vector<double> server_lateness;
  std::vector<double> first_frame;
  for (auto& run_ptr : runs) {
    SessionRun& run = *run_ptr;
    if (!run.opened) continue;
    absl::Status status =
        run.open_error.has_value() ? *run.open_error : run.final_status;
    if (status.ok()) {
      ++report.sessions_closed_ok;
    } else if (status.code() == absl::StatusCode::kCancelled &&
               run.cancelled_on_purpose) {
      ++report.client_disconnects;
    } else if (status.code() == absl::StatusCode::kCancelled &&
               run.cancelled_at_end) {
      ++report.sessions_cancelled_at_end;
    } else {
      const std::string code = absl::StatusCodeToString(status.code());
      ++report.errors[code];
      report.error_examples.emplace(code, std::string(status.message()));
    }
    absl::MutexLock lock(&run.mu);
    report.frames_delivered += run.frames;
    report.frames_missing += run.missing;
    report.frames_held_back += run.held_back;
    report.backpressure_events += run.backpressure_events;
    report.style_updates_acknowledged += run.style_acks;
    if (run.got_first) {
      ++report.sessions_started;
      first_frame.push_back(
          absl::ToDoubleSeconds(run.first_arrival - run.open_time));
      if (!options.pause_sessions) {
        const double covered =
            absl::ToDoubleSeconds(std::min(run.stream_end, end) -
                                  run.first_arrival) -
            run.origin;
        if (covered > 0) {
          report.frames_expected +=
              static_cast<int64_t>(std::floor(covered * fps)) + 1;
        }
      }
    }
    for (const double offset : run.offsets) {
      client_lateness.push_back(offset - run.origin);
    }
    server_lateness.insert(server_lateness.end(),
                           run.server_lateness.begin(),
                           run.server_lateness.end());
  }
  report.client_lateness = Summarize(std::move(client_lateness));
  report.server_lateness = Summarize(std::move(server_lateness));
  report.time_to_first_frame = Summarize(std::move(first_frame));
  runs.clear();  // every call has ended; destroys the sessions first
  return report;
}

std::string FormatReport(const Report& r) {
  std::string out;
  absl::StrAppendFormat(
      &out,
      "stylemotion-loadtest: %d session(s) on %d channel(s) to %s, %.1f s "
      "(ramp %.1f s)%s\n",
      r.sessions,
      r.channels,
      r.server,
      r.duration_seconds,
      r.ramp_seconds,
      r.paused ? ", paused after the first frame" : "");
  absl::StrAppendFormat(
      &out,
      "model: %s (%s), mode %s, %d style(s)/session, gibbs "
      "%s, %.0f fps (period %.1f ms), seed %d\n",
      r.model_id,
      r.model_kind,
      r.mode,
      r.styles_per_session,
      r.gibbs_iterations == 0
          ? absl::StrCat("default (", r.default_gibbs_iterations, ")")
          : absl::StrCat(r.gibbs_iterations),
      r.fps,
      r.fps > 0 ? 1e3 / r.fps : 0.0,
      r.seed);
  absl::StrAppendFormat(&out,
                        "sessions: %d opened, %d started, %d closed OK, %d "
                        "client disconnects (%.0f%% planned), %d cancelled at "
                        "end\n",
                        r.sessions_opened,
                        r.sessions_started,
                        r.sessions_closed_ok,
                        r.client_disconnects,
                        r.disconnect_fraction * 100,
                        r.sessions_cancelled_at_end);
  absl::StrAppendFormat(
      &out,
      "frames: %d delivered of %d scheduled (%.1f%%), %d missing, %d held "
      "back (%d backpressure events)\n",
      r.frames_delivered,
      r.frames_expected,
      r.frames_expected > 0 ? 100.0 * static_cast<double>(r.frames_delivered) /
                                  static_cast<double>(r.frames_expected)
                            : 0.0,
      r.frames_missing,
      r.frames_held_back,
      r.backpressure_events);
  absl::StrAppendFormat(&out,
                        "style updates: %d sent, %d acknowledged, %d refused\n",
                        r.style_updates_sent,
                        r.style_updates_acknowledged,
                        r.style_update_failures);
  absl::StrAppendFormat(&out,
                        "  %-20s %8s %8s %8s %8s %8s %9s\n",
                        "(ms)",
                        "mean",
                        "p50",
                        "p95",
                        "p99",
                        "max",
                        "count");
  out += SummaryLine("lateness (client)", r.client_lateness);
  out += SummaryLine("lateness (server)", r.server_lateness);
  out += SummaryLine("time to first frame", r.time_to_first_frame);
  if (r.errors.empty()) {
    out += "errors: none\n";
  } else {
    std::vector<std::string> parts;
    for (const auto& [code, count] : r.errors) {
      auto example = r.error_examples.find(code);
      parts.push_back(absl::StrCat(
          code,
          " x",
          count,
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
        s.pid,
        s.cpu_percent_of_one_core,
        s.cpu_percent_of_all_cores,
        s.cores,
        s.window_seconds,
        s.rss_start_kib / 1024.0,
        s.rss_end_kib / 1024.0,
        s.rss_peak_kib / 1024.0);
  } else {
    out += "server CPU/RSS: not measured (pass --server_pid)\n";
  }
  absl::StrAppendFormat(&out,
                        "load tester CPU: %.1f%% of one core; wall %.1f s; "
                        "machine load average %.2f -> %.2f\n",
                        r.client_cpu_percent_of_one_core,
                        r.wall_seconds,
                        r.load_average_start,
                        r.load_average_end);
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

// ---------------------------------------------------------------------------
// Capacity search.

absl::Status Validate(const CapacityOptions& options) {
  if (options.max_sessions_cap < 1 || options.max_sessions_cap > kMaxSessions) {
    return OptionError("CapacityOptions::max_sessions_cap",
                       absl::StrCat(options.max_sessions_cap),
                       absl::StrCat("in [1, ", kMaxSessions, "]"));
  }
  if (options.max_probes < 1 || options.max_probes > 64) {
    return OptionError("CapacityOptions::max_probes",
                       absl::StrCat(options.max_probes),
                       "in [1, 64]");
  }
  if (options.confirm_failures < 0 || options.confirm_failures > 5) {
    return OptionError("CapacityOptions::confirm_failures",
                       absl::StrCat(options.confirm_failures),
                       "in [0, 5]");
  }
  if (options.settle < absl::ZeroDuration() ||
      options.settle > absl::Seconds(60)) {
    return OptionError(
        "CapacityOptions::settle", Seconds(options.settle), "in [0, 60 s]");
  }
  Options probe = options.base;
  probe.sessions = options.max_sessions_cap;
  probe.duration = options.probe_duration;
  absl::Status status = Validate(probe);
  if (!status.ok()) {
    return absl::Status(
        status.code(),
        absl::StrCat("capacity probe (duration = probe_duration, sessions = "
                     "max_sessions_cap): ",
                     std::string(status.message())));
  }
  return absl::OkStatus();
}

namespace {

// One probe of the capacity search or the sweep: `sessions` sessions for
// `duration` (after `settle` when probes ran before; seeded by its position),
// judged against the latency target, appended to *probes and reported.
absl::Status RunProbe(
    const Options& base,
    absl::Duration duration,
    absl::Duration settle,
    int sessions,
    const std::function<void(int, const Report&, bool, const std::string&)>&
        on_probe,
    std::vector<CapacityProbe>* probes) {
  if (!probes->empty()) absl::SleepFor(settle);
  Options o = base;
  o.sessions = sessions;
  o.duration = duration;
  o.seed = base.seed + probes->size();
  ASSIGN_OR_RETURN(Report report, Run(o));
  CapacityProbe p;
  p.sessions = sessions;
  p.passed = MeetsLatencyTarget(report, &p.reason);
  p.report = std::move(report);
  probes->push_back(std::move(p));
  const CapacityProbe& last = probes->back();
  if (on_probe) {
    on_probe(static_cast<int>(probes->size()),
             last.report,
             last.passed,
             last.reason);
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CapacityReport> FindCapacity(const CapacityOptions& options) {
  RETURN_IF_ERROR(Validate(options));
  CapacityReport result;
  result.max_sessions_cap = options.max_sessions_cap;
  result.probe_seconds = absl::ToDoubleSeconds(options.probe_duration);

  // A server that crashes or cannot be reached is not a capacity limit: the
  // search stops, and the error says what the probes so far found.
  auto probes_so_far = [&result] {
    std::vector<std::string> parts;
    for (const CapacityProbe& p : result.probes) {
      parts.push_back(
          absl::StrCat("N=", p.sessions, p.passed ? " passed" : " failed"));
    }
    return parts.empty() ? std::string("none") : absl::StrJoin(parts, ", ");
  };
  auto probe = [&](int sessions) -> absl::StatusOr<bool> {
    const size_t before = result.probes.size();
    if (absl::Status s = RunProbe(options.base,
                                  options.probe_duration,
                                  options.settle,
                                  sessions,
                                  options.on_probe,
                                  &result.probes);
        !s.ok()) {
      return absl::Status(s.code(),
                          absl::StrCat("capacity search stopped at N=",
                                       sessions,
                                       ": ",
                                       s.message(),
                                       " (probes so far: ",
                                       probes_so_far(),
                                       ")"));
    }
    const CapacityProbe& last = result.probes.back();
    if (result.probes.size() > before &&
        last.report.errors.count("UNAVAILABLE") > 0) {
      return absl::UnavailableError(
          absl::StrCat("capacity search stopped at N=",
                       sessions,
                       ": the server became unavailable during the probe (",
                       last.report.errors.at("UNAVAILABLE"),
                       " sessions), which is not a "
                       "capacity limit (probes so far: ",
                       probes_so_far(),
                       ")"));
    }
    if (result.target_seconds == 0 && last.report.fps > 0) {
      result.target_seconds = 1.0 / last.report.fps;
    }
    return last.passed;
  };
  ASSIGN_OR_RETURN(CapacitySearchResult search,
                   SearchCapacity(options.max_sessions_cap,
                                  options.max_probes,
                                  options.confirm_failures,
                                  probe));
  result.capacity = search.capacity;
  result.smallest_failing = search.smallest_failing;
  result.reached_cap = search.reached_cap;
  result.probes_exhausted = search.probes_exhausted;
  return result;
}

absl::StatusOr<CapacitySearchResult> SearchCapacity(
    int max_sessions_cap,
    int max_probes,
    int confirm_failures,
    const std::function<absl::StatusOr<bool>(int sessions)>& probe) {
  CapacitySearchResult result;
  auto budget_left = [&]() { return result.probes < max_probes; };
  // N passes on its first passing try; fails only when every try fails.
  auto passes = [&](int n) -> absl::StatusOr<bool> {
    for (int attempt = 0; attempt <= confirm_failures && budget_left();
         ++attempt) {
      ++result.probes;
      ASSIGN_OR_RETURN(bool passed, probe(n));
      if (passed) return true;
    }
    return false;
  };

  int pass = 0;  // largest passing N
  int fail = 0;  // smallest failing N
  int n = 1;
  while (budget_left()) {
    ASSIGN_OR_RETURN(bool passed, passes(n));
    if (!passed) {
      fail = n;
      break;
    }
    pass = n;
    if (n >= max_sessions_cap) {
      result.reached_cap = true;
      break;
    }
    n = std::min(2 * n, max_sessions_cap);
  }
  while (fail > 0 && fail - pass > 1 && budget_left()) {
    const int mid = pass + (fail - pass) / 2;
    ASSIGN_OR_RETURN(bool passed, passes(mid));
    if (passed) {
      pass = mid;
    } else {
      fail = mid;
    }
  }
  result.capacity = pass;
  result.smallest_failing = fail;
  result.probes_exhausted = fail > 0 ? fail - pass > 1 : !result.reached_cap;
  return result;
}

std::string FormatProbe(int probe,
                        const Report& r,
                        bool passed,
                        const std::string& reason) {
  std::string line = absl::StrFormat(
      "probe %d: N=%d %s  lateness p50/p95/p99/max client %s/%s/%s/%s ms, "
      "server p99 %s ms; frames %d/%d, held back %d, errors %d",
      probe,
      r.sessions,
      passed ? "PASS" : "FAIL",
      Ms(r.client_lateness.p50),
      Ms(r.client_lateness.p95),
      Ms(r.client_lateness.p99),
      Ms(r.client_lateness.max),
      Ms(r.server_lateness.p99),
      r.frames_delivered,
      r.frames_expected,
      r.frames_held_back,
      r.error_count());
  if (r.server_stats.measured) {
    absl::StrAppendFormat(&line,
                          "; server CPU %.0f%% of one core, RSS %.1f MiB",
                          r.server_stats.cpu_percent_of_one_core,
                          r.server_stats.rss_end_kib / 1024.0);
  }
  // The load test shares the machine with a loopback server: its own CPU is
  // what the server could not use.
  absl::StrAppendFormat(&line,
                        "; client CPU %.0f%%; load avg %.1f",
                        r.client_cpu_percent_of_one_core,
                        r.load_average_end);
  if (!passed) absl::StrAppend(&line, " (", reason, ")");
  return line;
}

std::string FormatCapacityReport(const CapacityReport& c, bool with_probes) {
  std::string out;
  for (size_t i = 0; with_probes && i < c.probes.size(); ++i) {
    absl::StrAppend(&out,
                    FormatProbe(static_cast<int>(i + 1),
                                c.probes[i].report,
                                c.probes[i].passed,
                                c.probes[i].reason),
                    "\n");
  }
  absl::StrAppendFormat(&out,
                        "capacity: %d session(s) with p99 client lateness < "
                        "%.1f ms and no errors (probes of %.0f s, cap %d)",
                        c.capacity,
                        c.target_seconds * 1e3,
                        c.probe_seconds,
                        c.max_sessions_cap);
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

absl::Status Validate(const SweepOptions& options) {
  if (options.sessions.empty() || options.sessions.size() > 64) {
    return OptionError("SweepOptions::sessions",
                       absl::StrCat(options.sessions.size(), " values"),
                       "1 to 64 values");
  }
  if (options.settle < absl::ZeroDuration() ||
      options.settle > absl::Seconds(60)) {
    return OptionError(
        "SweepOptions::settle", Seconds(options.settle), "in [0, 60 s]");
  }
  for (int n : options.sessions) {
    Options probe = options.base;
    probe.sessions = n;
    probe.duration = options.probe_duration;
    absl::Status status = Validate(probe);
    if (!status.ok()) {
      return absl::Status(status.code(),
                          absl::StrCat("sweep probe (sessions = ",
                                       n,
                                       "): ",
                                       std::string(status.message())));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<CapacityProbe>> Sweep(const SweepOptions& options) {
  RETURN_IF_ERROR(Validate(options));
  std::vector<CapacityProbe> probes;
  for (int n : options.sessions) {
    RETURN_IF_ERROR(RunProbe(options.base,
                             options.probe_duration,
                             options.settle,
                             n,
                             options.on_probe,
                             &probes));
  }
  return probes;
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
                        double target_seconds,
                        double probe_seconds) {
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
