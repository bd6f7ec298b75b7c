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
//
// Exit codes: 0 the run (or search) completed, 1 it could not run (server
// unreachable, unknown model...), 2 bad arguments.
#include <cstdio>
#include <optional>
#include <string>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "client/load_test.h"
#include "client/types.h"

ABSL_FLAG(std::string,
          server,
          "127.0.0.1:50051",
          "server address; loopback only (127.0.0.0/8, localhost, [::1])");
ABSL_FLAG(std::string, model, "default_hfcrbm", "model id");
ABSL_FLAG(std::string,
          mode,
          "multipath",
          "interpolation mode: multipath or label");
ABSL_FLAG(int, sessions, 4, "concurrent sessions");
ABSL_FLAG(int, channels, 1, "gRPC channels (TCP connections), round-robin");
ABSL_FLAG(double,
          duration_seconds,
          10,
          "length of the run, ramp included (at most 600)");
ABSL_FLAG(double,
          ramp_seconds,
          1,
          "the sessions open evenly spread over this many seconds");
ABSL_FLAG(int,
          styles_per_session,
          2,
          "styles with weight > 0 in each random style vector (1 or 2)");
ABSL_FLAG(int, gibbs, 0, "Gibbs iterations per frame (0: the model's default)");
ABSL_FLAG(double,
          style_interval_seconds,
          3,
          "mean seconds between random style updates of a session (uniform in "
          "[0.5, 1.5] x this; 0: none)");
ABSL_FLAG(double,
          max_transition_seconds,
          1,
          "each style update's transition is uniform in [0, this]");
ABSL_FLAG(double,
          disconnect_fraction,
          0,
          "fraction of the sessions that cancel at a random time");
ABSL_FLAG(uint64_t, seed, 1, "seed of every random choice of the run");
ABSL_FLAG(
    int,
    server_pid,
    0,
    "the server's pid on this machine, for CPU and RSS (0: not measured)");
ABSL_FLAG(
    bool,
    pause_sessions,
    false,
    "PAUSE every session after its first frame and keep it open idle (for "
    "per-session memory with --server_pid)");
ABSL_FLAG(bool, json, false, "print one JSON object instead of text");
ABSL_FLAG(bool,
          find_capacity,
          false,
          "search for the largest N with p99 client lateness < one frame "
          "period and no errors");
ABSL_FLAG(int, max_sessions_cap, 64, "--find_capacity: largest N probed");
ABSL_FLAG(double,
          probe_seconds,
          10,
          "--find_capacity: length of each probe run (at most 600)");
ABSL_FLAG(int, max_probes, 12, "--find_capacity: most probes to run");

namespace stylemotion::client {
namespace {

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

int Main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "Load-tests a stylemotion-server on loopback.\n"
      "  stylemotion-loadtest --sessions=N --duration_seconds=T "
      "[--server_pid=PID] [--json]\n"
      "  stylemotion-loadtest --find_capacity --max_sessions_cap=N "
      "--probe_seconds=T");
  absl::ParseCommandLine(argc, argv);

  loadtest::Options options;
  options.server = absl::GetFlag(FLAGS_server);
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
  const bool json = absl::GetFlag(FLAGS_json);

  if (!absl::GetFlag(FLAGS_find_capacity)) {
    if (absl::Status s = loadtest::Validate(options); !s.ok()) {
      std::fprintf(stderr, "stylemotion-loadtest: %s\n", s.ToString().c_str());
      return kExitUsage;
    }
    absl::StatusOr<loadtest::Report> report = loadtest::Run(options);
    if (!report.ok()) {
      std::fprintf(stderr,
                   "stylemotion-loadtest: %s\n",
                   report.status().ToString().c_str());
      return kExitFailed;
    }
    const std::string text = json ? loadtest::ReportToJson(*report) + "\n"
                                  : loadtest::FormatReport(*report);
    std::fputs(text.c_str(), stdout);
    return 0;
  }

  loadtest::CapacityOptions capacity;
  capacity.base = options;
  capacity.max_sessions_cap = absl::GetFlag(FLAGS_max_sessions_cap);
  capacity.probe_duration = absl::Seconds(absl::GetFlag(FLAGS_probe_seconds));
  capacity.max_probes = absl::GetFlag(FLAGS_max_probes);
  // Progress goes to stderr under --json so stdout stays one JSON object.
  FILE* progress = json ? stderr : stdout;
  capacity.on_probe = [progress](int probe,
                                 const loadtest::Report& report,
                                 bool passed,
                                 const std::string& reason) {
    std::fprintf(progress,
                 "%s\n",
                 loadtest::FormatProbe(probe, report, passed, reason).c_str());
    std::fflush(progress);
  };
  if (absl::Status s = loadtest::Validate(capacity); !s.ok()) {
    std::fprintf(stderr, "stylemotion-loadtest: %s\n", s.ToString().c_str());
    return kExitUsage;
  }
  absl::StatusOr<loadtest::CapacityReport> result =
      loadtest::FindCapacity(capacity);
  if (!result.ok()) {
    std::fprintf(stderr,
                 "stylemotion-loadtest: %s\n",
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

}  // namespace
}  // namespace stylemotion::client

int main(int argc, char** argv) {
  return stylemotion::client::Main(argc, argv);
}
