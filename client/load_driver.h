// The engine of stylemotion-loadtest (client/loadtest_main.cc): N concurrent
// real-time sessions against a stylemotion-server on loopback, with a ramp,
// random style updates and random early disconnects, for a bounded time; and a
// capacity search over N.
//
//   client::loadtest::Options options;
//   options.server = "127.0.0.1:50051";
//   options.sessions = 8;
//   absl::StatusOr<client::loadtest::Report> report =
//   client::loadtest::Run(options); std::cout <<
//   client::loadtest::FormatReport(*report);
//
// Threading: Run() drives every session from the calling thread (opens, style
// updates, disconnects, the end of the run) with one timed event queue; frames
// and events arrive on gRPC's callback thread pool through the client
// library's callback mode. There is no thread per session.
//
// Lateness. The client-side lateness of frame i of a session is
//   arrival(i) - (start + i / fps),
// where `start` is when the session's schedule began, estimated on the
// client's clock as the minimum over the session's frames of
//   arrival(j) - j / fps - Frame(j).lateness_seconds
// (the server's due time of frame j is start + j / fps, so each term is start
// plus that frame's transit time, and the minimum is the tightest estimate).
// SessionStarted's arrival is not used: the server starts real-time schedules
// on its tick grid, up to one tick later, which would bias every frame by up
// to a frame period. Frames the server held back for a slow reader count as
// late against the original schedule.
// Server-reported lateness is Frame.lateness_seconds. Percentiles are exact
// (nearest rank) over every frame of every session.
#ifndef STYLEMOTION_CLIENT_LOAD_DRIVER_H_
#define STYLEMOTION_CLIENT_LOAD_DRIVER_H_

#include <grpcpp/security/credentials.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "client/percentile.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client::loadtest {

// Longest run (and longest capacity probe) the tool accepts.
inline constexpr absl::Duration kMaxDuration = absl::Seconds(600);
// Largest number of sessions and of channels.
inline constexpr int kMaxSessions = 4096;
inline constexpr int kMaxChannels = 256;

struct Options {
  // host:port of the server; only loopback is accepted
  // (ValidateLoopbackTarget).
  std::string server = "127.0.0.1:50051";
  // The channels' credentials (TLS: tls_credentials.h); null: plaintext.
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  // With TLS: the name the server's certificate must carry, when it is not
  // the host in `server` (a production certificate on a loopback test).
  std::string tls_server_name;
  // For a server with --auth_tokens_file (ClientOptions::bearer_token).
  std::string bearer_token;
  std::string model_id = "default_hfcrbm";
  v1::InterpolationMode mode = v1::INTERPOLATION_MODE_MULTI_PATH;
  int sessions = 4;
  // Sessions are spread round-robin over this many channels (each its own TCP
  // connection).
  int channels = 1;
  // Crowd mode when > 1: the `sessions` are characters, this many to a
  // stream (the last stream may have fewer). Each stream's first character is
  // its own session; the others are added to it (AddCharacter), steered by
  // character_id, and disconnect by RemoveCharacter. Streams, not characters,
  // are spread over the channels. The server's --max_characters_per_stream
  // bounds it (16 by default).
  int characters_per_stream = 1;
  // Whole run, ramp included; at most kMaxDuration.
  absl::Duration duration = absl::Seconds(10);
  // Session k of N opens at ramp * k / N; must be shorter than `duration`.
  absl::Duration ramp = absl::Seconds(1);
  // Styles with weight > 0 in each random style vector: 1 or 2.
  int styles_per_session = 2;
  int gibbs_iterations = 0;  // 0: the model's default
  // Each session changes its style at intervals drawn uniformly from
  // [0.5, 1.5] * style_interval; zero: never.
  absl::Duration style_interval = absl::Seconds(3);
  // Each style update's transition is drawn uniformly from [0, max_transition].
  absl::Duration max_transition = absl::Seconds(1);
  // This fraction of the sessions (rounded to nearest) cancels its call at a
  // random time between 10% and 90% of its planned life. In crowd mode, this
  // fraction of the added characters is removed instead; a stream's own
  // session stays.
  double disconnect_fraction = 0;
  uint64_t seed = 1;  // style vectors, timings and the sessions' rng seeds
  // When > 0: the server's pid, for CPU (/proc/PID/stat) and RSS
  // (/proc/PID/status); it must run on this machine.
  int server_pid = 0;
  // Pause every session once its first frame has arrived and keep it open,
  // idle, until the end (to measure the memory of idle sessions); no style
  // updates or disconnects then. Not in crowd mode.
  bool pause_sessions = false;
  // At the end every live session is sent CLOSE; those still running after
  // this are cancelled.
  absl::Duration end_grace = absl::Seconds(5);
  // How long to wait for the server to answer before the run.
  absl::Duration connect_timeout = absl::Seconds(10);
};

// OK for "127.x.y.z:port", "localhost:port" and "[::1]:port" (optionally
// behind a "dns:///", "ipv4:" or "ipv6:" scheme); INVALID_ARGUMENT, naming
// the target and the rule, for anything else.
absl::Status ValidateLoopbackTarget(std::string_view target);

// Checks every field (the loopback rule included); the message names the
// field, the value and the rule.
absl::Status Validate(const Options& options);

// Exact percentiles by nearest rank: the smallest sample such that at least
// p% of the samples are <= it. All zero when count == 0.
struct Summary {
  int64_t count = 0;
  double mean = 0;
  double p50 = 0;
  double p95 = 0;
  double p99 = 0;
  double max = 0;
};
Summary Summarize(std::vector<double> samples);

// The server process over the run (when Options::server_pid > 0).
struct ServerStats {
  bool measured = false;
  int pid = 0;
  int cores = 0;              // online CPUs of this machine
  double cpu_seconds = 0;     // utime + stime over the measured window
  double window_seconds = 0;  // wall time of that window
  double cpu_percent_of_one_core = 0;
  double cpu_percent_of_all_cores = 0;
  int64_t rss_start_kib = 0;  // VmRSS before the first session opened
  int64_t rss_end_kib = 0;    // VmRSS at the end, every surviving session open
  int64_t rss_peak_kib = 0;   // largest VmRSS sampled (once a second)
};

struct Report {
  // What ran.
  std::string server;
  std::string model_id;
  std::string model_kind;  // "HFCRBM", "FCRBM"
  std::string mode;        // "multipath", "label"
  double fps = 0;
  int gibbs_iterations = 0;  // as requested (0: the model's default)
  int default_gibbs_iterations = 0;
  int sessions = 0;  // characters, in crowd mode
  int channels = 0;
  int characters_per_stream = 1;
  int streams = 0;  // calls: sessions / characters_per_stream, rounded up
  int styles_per_session = 0;
  double duration_seconds = 0;
  double ramp_seconds = 0;
  double disconnect_fraction = 0;
  bool paused = false;
  uint64_t seed = 0;
  double wall_seconds = 0;  // first open to the last call's end

  // Sessions.
  int sessions_opened = 0;   // calls started
  int sessions_started = 0;  // received at least one frame
  // Cancelled (or removed, in crowd mode) on purpose: their CANCELLED is not
  // an error.
  int client_disconnects = 0;
  int sessions_closed_ok = 0;  // ended with OK (CLOSE at the end, frame limit)
  int sessions_cancelled_at_end = 0;  // still running end_grace after CLOSE
  // Every other final status, by gRPC code name ("UNAVAILABLE": 2), and the
  // first message of each code.
  std::map<std::string, int64_t> errors;
  std::map<std::string, std::string> error_examples;
  int64_t error_count() const;

  // Frames.
  int64_t frames_delivered = 0;
  // Frame periods each session's schedule covered while it was meant to
  // stream (from its frame 0 to its disconnect or the end of the run).
  int64_t frames_expected = 0;
  int64_t frames_missing = 0;  // gaps in frame indices (should be 0)
  // Sum over sessions of the server's KIND_BACKPRESSURE frames_held_back.
  int64_t frames_held_back = 0;
  int64_t backpressure_events = 0;
  int64_t style_updates_sent = 0;
  int64_t style_updates_acknowledged = 0;  // KIND_STYLE_UPDATED events
  int64_t style_update_failures = 0;       // SetStyle refused on a live session

  // Seconds.
  Summary client_lateness;
  Summary server_lateness;
  Summary time_to_first_frame;  // from the call's start to frame 0
  // From SetStyle to the arrival of the first frame made with that update
  // (the frame its KIND_STYLE_UPDATED event names); an update replaced before
  // its frame came is not counted.
  Summary style_update_latency;

  ServerStats server_stats;
  double client_cpu_percent_of_one_core = 0;  // this process
  // 1-minute load average of this machine (/proc/loadavg) before the first
  // session opened and at the end: other work on the machine skews lateness.
  double load_average_start = 0;
  double load_average_end = 0;
};

// Runs one load test (blocks for about options.duration). Errors are for runs
// that could not happen (bad options, server unreachable, unknown model);
// everything that went wrong during the run is in the report.
absl::StatusOr<Report> Run(const Options& options);

// The capacity rule: no errors, every session (but those disconnected on
// purpose) received frames, at least 95% of the expected frames (a stalled
// server delivers few frames, none of them late), and client-side p99 lateness
// below one frame period. Sets *reason (when given) to why not.
bool MeetsLatencyTarget(const Report& report, std::string* reason = nullptr);

// Multi-line, human-readable.
std::string FormatReport(const Report& report);
// One JSON object with every field of the report.
std::string ReportToJson(const Report& report);

// --find_capacity: probes of `probe_duration` each, N = 1, 2, 4, ... until a
// probe fails or max_sessions_cap is reached, then a binary search between
// the largest passing and the smallest failing N; at most max_probes probes.
// A failing N is probed again up to confirm_failures times and counts as
// failing only if every try fails: on a shared machine one stall of another
// tenant fails a probe at any N, and without a retry that one stall ends the
// search far below the knee. A real overload fails every try.
struct CapacityOptions {
  Options base;  // sessions and duration are set per probe
  int max_sessions_cap = 64;
  absl::Duration probe_duration = absl::Seconds(10);
  int max_probes = 16;
  int confirm_failures = 1;
  // Pause between probes so the server has released the previous sessions.
  absl::Duration settle = absl::Seconds(1);
  // Called after each probe (e.g. to print progress).
  std::function<void(int probe, const Report& report, bool passed,
                     const std::string& reason)>
      on_probe;
};

struct CapacityProbe {
  int sessions = 0;
  bool passed = false;
  std::string reason;  // why it failed; empty when it passed
  Report report;
};

struct CapacityReport {
  double target_seconds = 0;  // one frame period
  // The largest N that passed (0 if N = 1 failed).
  int capacity = 0;
  // The smallest N that failed (0 if none did).
  int smallest_failing = 0;
  bool reached_cap = false;       // max_sessions_cap passed
  bool probes_exhausted = false;  // max_probes ran out before the search ended
  int max_sessions_cap = 0;
  double probe_seconds = 0;
  std::vector<CapacityProbe> probes;
};

absl::Status Validate(const CapacityOptions& options);
absl::StatusOr<CapacityReport> FindCapacity(const CapacityOptions& options);

// The search of FindCapacity over any probe (a fake one in tests): probe(N)
// returns whether N sessions passed, or an error that ends the search.
struct CapacitySearchResult {
  int capacity = 0;          // largest passing N
  int smallest_failing = 0;  // 0 if none failed
  bool reached_cap = false;
  bool probes_exhausted = false;
  int probes = 0;  // probes run, retries included
};
absl::StatusOr<CapacitySearchResult> SearchCapacity(
    int max_sessions_cap, int max_probes, int confirm_failures,
    const std::function<absl::StatusOr<bool>(int sessions)>& probe);

// One line per probe: "probe 3: N=4 PASS p99 client 12.3 ms ...".
std::string FormatProbe(int probe, const Report& report, bool passed,
                        const std::string& reason);
// The probes (one line each, unless with_probes is false), then the answer.
std::string FormatCapacityReport(const CapacityReport& report,
                                 bool with_probes = true);
// {"target_seconds":..., "capacity":..., "probes":[{"sessions":..,
// "passed":.., "reason":.., "report":{...}}, ...]}
std::string CapacityReportToJson(const CapacityReport& report);

// --sweep: one probe per N in `sessions` (for a plot of lateness against N),
// with the same probe length and settle pause as the capacity search.
struct SweepOptions {
  Options base;  // sessions and duration are set per probe
  std::vector<int> sessions;
  absl::Duration probe_duration = absl::Seconds(10);
  absl::Duration settle = absl::Seconds(1);
  std::function<void(int probe, const Report& report, bool passed,
                     const std::string& reason)>
      on_probe;
};

absl::Status Validate(const SweepOptions& options);
// The probes in the order of options.sessions (CapacityProbe per N).
absl::StatusOr<std::vector<CapacityProbe>> Sweep(const SweepOptions& options);
// {"target_seconds":..., "probe_seconds":..., "probes":[...]} as in
// CapacityReportToJson.
std::string SweepToJson(const std::vector<CapacityProbe>& probes,
                        double target_seconds, double probe_seconds);

}  // namespace stylemotion::client::loadtest

#endif  // STYLEMOTION_CLIENT_LOAD_DRIVER_H_
