// stylemotion-loadtest: N concurrent real-time sessions against a
// stylemotion-server on loopback, with a ramp, random style updates and random
// early disconnects; reports frames, lateness percentiles, errors by status
// code and the server's CPU and RSS. With --find_capacity, searches for the
// largest N whose p99 client-side lateness stays under one frame period with no
// errors.
//
//   stylemotion-loadtest --server=127.0.0.1:50051 --sessions=4
//       --duration_seconds=30 --server_pid=$(pidof stylemotion-server)
//   stylemotion-loadtest --find_capacity --max_sessions_cap=32
//       --probe_seconds=10 --styles_per_session=1 --json
//   stylemotion-loadtest --sweep=8,16,24,32 --probe_seconds=10
//       --plot_png=docs/img/lateness.png
//   stylemotion-loadtest --find_capacity --characters_per_stream=16  # crowds
//
// Exit codes: 0 the run (or search) completed, 1 it could not run (server
// unreachable, unknown model...), 2 bad arguments.
#include <algorithm>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "client/load_driver.h"
#include "client/tls_flags.h"
#include "client/types.h"
#include "common/file_util.h"
#include "common/program_usage.h"
#include "models/render/plot.h"

ABSL_FLAG(std::string, server, "127.0.0.1:50051",
          "server address; loopback only (127.0.0.0/8, localhost, [::1])");
ABSL_FLAG(std::string, model, "default_hfcrbm", "model id");
ABSL_FLAG(std::string, mode, "multipath",
          "interpolation mode: multipath or label");
ABSL_FLAG(int, sessions, 4, "concurrent sessions");
ABSL_FLAG(int, channels, 1, "gRPC channels (TCP connections), round-robin");
ABSL_FLAG(int, characters_per_stream, 1,
          "crowd mode when > 1: --sessions counts characters, this many "
          "added to each stream (the server's --max_characters_per_stream "
          "bounds it)");
ABSL_FLAG(double, duration_seconds, 10,
          "length of the run, ramp included (at most 600)");
ABSL_FLAG(double, ramp_seconds, 1,
          "the sessions open evenly spread over this many seconds");
ABSL_FLAG(int, styles_per_session, 2,
          "styles with weight > 0 in each random style vector (1 or 2)");
ABSL_FLAG(int, gibbs, 0, "Gibbs iterations per frame (0: the model's default)");
ABSL_FLAG(double, style_interval_seconds, 3,
          "mean seconds between random style updates of a session (uniform in "
          "[0.5, 1.5] x this; 0: none)");
ABSL_FLAG(double, max_transition_seconds, 1,
          "each style update's transition is uniform in [0, this]");
ABSL_FLAG(double, disconnect_fraction, 0,
          "fraction of the sessions that cancel at a random time");
ABSL_FLAG(uint64_t, seed, 1, "seed of every random choice of the run");
ABSL_FLAG(
    int, server_pid, 0,
    "the server's pid on this machine, for CPU and RSS (0: not measured)");
ABSL_FLAG(
    bool, pause_sessions, false,
    "PAUSE every session after its first frame and keep it open idle (for "
    "per-session memory with --server_pid)");
ABSL_FLAG(bool, json, false, "print one JSON object instead of text");
ABSL_FLAG(bool, find_capacity, false,
          "search for the largest N with p99 client lateness < one frame "
          "period and no errors");
ABSL_FLAG(int, max_sessions_cap, 64, "--find_capacity: largest N probed");
ABSL_FLAG(double, probe_seconds, 10,
          "--find_capacity: length of each probe run (at most 600)");
ABSL_FLAG(int, max_probes, 16,
          "--find_capacity: most probes to run (retries included)");
ABSL_FLAG(int, confirm_failures, 1,
          "--find_capacity: probe a failing N again up to this many times; "
          "it fails only if every try fails (0..5)");
ABSL_FLAG(std::vector<std::string>, sweep, {},
          "comma-separated N values: one probe of --probe_seconds per N (for "
          "a plot of lateness against N)");
ABSL_FLAG(std::string, plot_png, "",
          "--sweep: also write client lateness p50/p95/p99 against N as a PNG");
ABSL_FLAG(std::string, plot_title, "",
          "--sweep: the plot's title (default: model, mode and styles)");

namespace stylemotion::client {
namespace {

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

// p50, p95 and p99 client lateness (ms, log scale) at x = N, with the one
// frame period target. WriteLinePlot puts value i at x = i + 1 and joins
// finite points, so N values not probed are NaN.
absl::Status WriteLatenessPlot(
    const std::string& path, const std::vector<loadtest::CapacityProbe>& probes,
    double target_seconds, const std::string& title) {
  int max_n = 0;
  for (const loadtest::CapacityProbe& p : probes)
    max_n = std::max(max_n, p.sessions);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<render::Series> series = {{"p50", {}}, {"p95", {}}, {"p99", {}}};
  for (render::Series& s : series) s.values.assign(max_n, nan);
  for (const loadtest::CapacityProbe& p : probes) {
    const loadtest::Summary& l = p.report.client_lateness;
    // Floor at 0.1 ms for the log scale.
    series[0].values[p.sessions - 1] = std::max(1e3 * l.p50, 0.1);
    series[1].values[p.sessions - 1] = std::max(1e3 * l.p95, 0.1);
    series[2].values[p.sessions - 1] = std::max(1e3 * l.p99, 0.1);
  }
  if (target_seconds > 0) {
    series.push_back({"one frame period", {}});
    series.back().values.assign(max_n, 1e3 * target_seconds);
  }
  render::LinePlotOptions options;
  options.title = title;
  options.x_label = "concurrent sessions N";
  options.y_label = "lateness (ms, log)";
  options.log_y = true;
  return render::WriteLinePlot(path, series, options);
}

// The run's options from the flags; 0, or the exit code after the error.
int OptionsFromFlags(loadtest::Options* options_out) {
  loadtest::Options& options = *options_out;
  options.server = absl::GetFlag(FLAGS_server);
  absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
      ChannelCredentialsFromFlags();
  if (!credentials.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n",
                 std::string(credentials.status().message()).c_str());
    return kExitUsage;
  }
  options.credentials = *std::move(credentials);
  options.tls_server_name = TlsServerNameFromFlags();
  absl::StatusOr<std::string> token = BearerTokenFromFlags();
  if (!token.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n",
                 std::string(token.status().message()).c_str());
    return kExitUsage;
  }
  options.bearer_token = *std::move(token);
  options.model_id = absl::GetFlag(FLAGS_model);
  const std::optional<v1::InterpolationMode> mode =
      StringToInterpolationMode(absl::GetFlag(FLAGS_mode));
  if (!mode.has_value()) {
    std::fprintf(stderr,
                 "stylemotion-loadtest: --mode=%s: use multipath or label\n",
                 absl::GetFlag(FLAGS_mode).c_str());
    return kExitUsage;
  }
  options.mode = *mode;
  options.sessions = absl::GetFlag(FLAGS_sessions);
  options.channels = absl::GetFlag(FLAGS_channels);
  options.characters_per_stream = absl::GetFlag(FLAGS_characters_per_stream);
  options.duration = absl::Seconds(absl::GetFlag(FLAGS_duration_seconds));
  options.ramp = absl::Seconds(absl::GetFlag(FLAGS_ramp_seconds));
  options.styles_per_session = absl::GetFlag(FLAGS_styles_per_session);
  options.gibbs_iterations = absl::GetFlag(FLAGS_gibbs);
  options.style_interval =
      absl::Seconds(absl::GetFlag(FLAGS_style_interval_seconds));
  options.max_transition =
      absl::Seconds(absl::GetFlag(FLAGS_max_transition_seconds));
  options.disconnect_fraction = absl::GetFlag(FLAGS_disconnect_fraction);
  options.seed = absl::GetFlag(FLAGS_seed);
  options.server_pid = absl::GetFlag(FLAGS_server_pid);
  options.pause_sessions = absl::GetFlag(FLAGS_pause_sessions);
  return 0;
}

// A probe's line, on stderr under --json so stdout stays one JSON object.
std::function<void(int, const loadtest::Report&, bool, const std::string&)>
ProbePrinter(bool json) {
  return [json](int probe, const loadtest::Report& report, bool passed,
                const std::string& reason) {
    FILE* progress = json ? stderr : stdout;
    std::fprintf(progress, "%s\n",
                 loadtest::FormatProbe(probe, report, passed, reason).c_str());
    std::fflush(progress);
  };
}

// --sweep: one probe per session count, a JSON report and a plot.
int RunSweep(const loadtest::Options& options, bool json) {
  const auto print_probe = ProbePrinter(json);
  if (absl::GetFlag(FLAGS_find_capacity)) {
    std::fprintf(stderr,
                 "stylemotion-loadtest: --sweep and --find_capacity are "
                 "exclusive\n");
    return kExitUsage;
  }
  // Checked before the probes, which take minutes.
  if (const std::string png = absl::GetFlag(FLAGS_plot_png); !png.empty()) {
    if (absl::Status s = CheckCanCreateFile("plot_png", png); !s.ok()) {
      std::fprintf(stderr, "stylemotion-loadtest: %s\n",
                   std::string(s.message()).c_str());
      return kExitUsage;
    }
  }
  loadtest::SweepOptions sweep;
  sweep.base = options;
  sweep.probe_duration = absl::Seconds(absl::GetFlag(FLAGS_probe_seconds));
  sweep.on_probe = print_probe;
  for (const std::string& value : absl::GetFlag(FLAGS_sweep)) {
    int n = 0;
    if (!absl::SimpleAtoi(value, &n)) {
      std::fprintf(stderr,
                   "stylemotion-loadtest: --sweep value '%s' is not an "
                   "integer\n",
                   value.c_str());
      return kExitUsage;
    }
    sweep.sessions.push_back(n);
  }
  if (absl::Status s = loadtest::Validate(sweep); !s.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  absl::StatusOr<std::vector<loadtest::CapacityProbe>> probes =
      loadtest::Sweep(sweep);
  if (!probes.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n",
                 probes.status().ToString().c_str());
    return kExitFailed;
  }
  const double fps = probes->empty() ? 0 : probes->front().report.fps;
  const double target = fps > 0 ? 1.0 / fps : 0;
  if (json) {
    std::fputs(
        (loadtest::SweepToJson(*probes, target,
                               absl::ToDoubleSeconds(sweep.probe_duration)) +
         "\n")
            .c_str(),
        stdout);
  }
  const std::string png = absl::GetFlag(FLAGS_plot_png);
  if (!png.empty()) {
    std::string title = absl::GetFlag(FLAGS_plot_title);
    if (title.empty()) {
      title = absl::StrCat("client lateness, ", options.model_id, " ",
                           absl::GetFlag(FLAGS_mode), ", ",
                           options.styles_per_session, " style(s)/session");
    }
    if (absl::Status s = WriteLatenessPlot(png, *probes, target, title);
        !s.ok()) {
      std::fprintf(stderr, "stylemotion-loadtest: %s\n", s.ToString().c_str());
      return kExitFailed;
    }
  }
  return 0;
}

// One run of --sessions for --duration_seconds.
int RunOnce(const loadtest::Options& options, bool json) {
  if (absl::Status s = loadtest::Validate(options); !s.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  absl::StatusOr<loadtest::Report> report = loadtest::Run(options);
  if (!report.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n",
                 report.status().ToString().c_str());
    return kExitFailed;
  }
  const std::string text = json ? loadtest::ReportToJson(*report) + "\n"
                                : loadtest::FormatReport(*report);
  std::fputs(text.c_str(), stdout);
  return 0;
}

// --find_capacity: the most sessions that stay on time.
int RunFindCapacity(const loadtest::Options& options, bool json) {
  const auto print_probe = ProbePrinter(json);
  loadtest::CapacityOptions capacity;
  capacity.base = options;
  capacity.max_sessions_cap = absl::GetFlag(FLAGS_max_sessions_cap);
  capacity.probe_duration = absl::Seconds(absl::GetFlag(FLAGS_probe_seconds));
  capacity.max_probes = absl::GetFlag(FLAGS_max_probes);
  capacity.confirm_failures = absl::GetFlag(FLAGS_confirm_failures);
  capacity.on_probe = print_probe;
  if (absl::Status s = loadtest::Validate(capacity); !s.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  absl::StatusOr<loadtest::CapacityReport> result =
      loadtest::FindCapacity(capacity);
  if (!result.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n",
                 result.status().ToString().c_str());
    return kExitFailed;
  }
  if (json) {
    std::fputs((loadtest::CapacityReportToJson(*result) + "\n").c_str(),
               stdout);
  } else {
    // The probes were printed as they finished; the answer last.
    std::fputs(
        loadtest::FormatCapacityReport(*result, /*with_probes=*/false).c_str(),
        stdout);
  }
  return 0;
}

int Main(int argc, char** argv) {
  stylemotion::SetProgramUsage(
      "Load-tests a stylemotion-server on loopback.\n"
      "  stylemotion-loadtest --sessions=N --duration_seconds=T "
      "[--server_pid=PID] [--json]\n"
      "  stylemotion-loadtest --find_capacity --max_sessions_cap=N "
      "--probe_seconds=T\n"
      "  stylemotion-loadtest --sweep=4,8,16 --probe_seconds=T "
      "[--plot_png=FILE]",
      __FILE__, {TlsFlagsFile()});
  stylemotion::ParseCommandLine(argc, argv);

  loadtest::Options options;
  if (int code = OptionsFromFlags(&options); code != 0) return code;
  const bool json = absl::GetFlag(FLAGS_json);
  if (!absl::GetFlag(FLAGS_sweep).empty()) return RunSweep(options, json);
  if (!absl::GetFlag(FLAGS_find_capacity)) return RunOnce(options, json);
  return RunFindCapacity(options, json);
}

}  // namespace
}  // namespace stylemotion::client

int main(int argc, char** argv) {
  return stylemotion::client::Main(argc, argv);
}
