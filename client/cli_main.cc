// stylemotion: the command-line client of stylemotion-server.
//
//   stylemotion models [--server=127.0.0.1:50051]
//   stylemotion stream --model=default_hfcrbm --style march=1
//       --at 5s march=0.5,quickwalk=0.5 --at 10s quickwalk=1 --duration=15s
//       [--fast] [--mode=multipath|label] [--record=out.bvh] [--seed=N]
//       [--gibbs=N] [--raw_motion | --hold_planted_feet]
//       [--coordinates=native|unity|unreal]
//   stylemotion bake --model=default_hfcrbm --style march=1 [--at ...]
//       --duration=10s --out=clip.bvh
//
// The style schedule (--style W, --at T[+R] W, repeatable) is not an absl flag:
// it is taken out of argv before the flags are parsed
// (client/style_schedule.h has the syntax). Exit codes: 0 success (and
// --help), 1 the server or a file failed, 2 bad arguments, 130 a stream
// aborted by a second Ctrl-C.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/flags/commandlineflag.h"
#include "absl/flags/flag.h"
#include "absl/flags/reflection.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "client/bvh_recorder.h"
#include "client/client.h"
#include "client/style_schedule.h"
#include "client/tls_flags.h"
#include "client/types.h"
#include "common/file_util.h"
#include "common/program_usage.h"

ABSL_FLAG(std::string, server, "127.0.0.1:50051", "server address (host:port)");

ABSL_FLAG(std::string, model, "default_hfcrbm",
          "model id (see `stylemotion models`)");
ABSL_FLAG(absl::Duration, duration, absl::ZeroDuration(),
          "length of the motion, e.g. 15s; stream: 0 runs until Ctrl-C or the "
          "server's frame limit; bake: 0 means 10s");
ABSL_FLAG(bool, fast, false,
          "stream: as fast as the client reads instead of real time");
ABSL_FLAG(
    std::string, mode, "",
    "interpolation mode: multipath or label (empty: the server's default)");
ABSL_FLAG(std::string, record, "",
          "stream: write the received motion to this BVH file");
ABSL_FLAG(std::string, out, "", "bake: the BVH file to write (required)");
ABSL_FLAG(std::string, seed, "",
          "RNG seed (unsigned integer; empty: the server picks one)");
ABSL_FLAG(std::string, seed_clip, "",
          "seed clip name (empty: the server's default)");
ABSL_FLAG(int, seed_offset, 0,
          "first frame of the seed window in the seed clip");
ABSL_FLAG(int, gibbs, 0, "Gibbs iterations per frame (0: the model's default)");
ABSL_FLAG(bool, raw_motion, false,
          "stream the model's output unchanged (no foot-contact cleanup)");
ABSL_FLAG(bool, hold_planted_feet, false,
          "the foot-contact cleanup also bends planted legs to hold each foot "
          "where it touched down (feet slide less; the legs are no longer the "
          "model's pose)");
ABSL_FLAG(
    std::string, coordinates, "native",
    "output coordinates: native, unity or unreal (BVH output needs native)");
ABSL_FLAG(absl::Duration, timeout, absl::Seconds(10),
          "deadline of discovery calls and of the session start; a stream "
          "that gets no frame for this long gives up");
ABSL_FLAG(absl::Duration, bake_timeout, absl::Minutes(5),
          "bake: deadline of the bake call (a long clip with many Gibbs "
          "iterations takes a while)");
ABSL_FLAG(bool, status, true, "stream: show the live status line on stderr");

namespace stylemotion::client {
namespace {

constexpr char kUsage[] =
    "streams motion from a stylemotion-server.\n"
    "\n"
    "  stylemotion models [--server=127.0.0.1:50051]\n"
    "  stylemotion stream --model=default_hfcrbm --style march=1 \\\n"
    "      --at 5s march=0.5,quickwalk=0.5 --at 10s quickwalk=1 --duration=15s "
    "\\\n"
    "      [--fast] [--mode=multipath|label] [--record=out.bvh] [--seed=N] \\\n"
    "      [--gibbs=N] [--raw_motion | --hold_planted_feet] \\\n"
    "      [--coordinates=native|unity|unreal]\n"
    "  stylemotion bake --model=default_hfcrbm --style march=1 [--at ...] \\\n"
    "      --duration=10s --out=clip.bvh [--bake_timeout=5m]\n"
    "\n"
    "Style schedule: --style NAME=W[,NAME=W...] gives the starting weights; "
    "each\n"
    "--at T WEIGHTS switches at T (e.g. 5s, 500ms, 1m30s) and --at T+R WEIGHTS "
    "ramps\n"
    "linearly over R. Keys go in increasing time order. The times are frame "
    "times,\n"
    "applied exactly and alike in both: from the first frame at or after T "
    "(a stream\n"
    "sends each key up to 1 s ahead as StyleUpdate.at_frame; a bake schedules "
    "it).\n"
    "Exit codes: 0 success (and --help), 1 server or file error, 2 bad "
    "arguments, 130 a stream aborted by a second Ctrl-C.";

constexpr int kExitServer = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInterrupted = 130;  // 128 + SIGINT, as shells report it

volatile std::sig_atomic_t g_interrupts = 0;
void OnInterrupt(int) { g_interrupts = g_interrupts + 1; }

int UsageError(const std::string& message) {
  std::fprintf(stderr, "stylemotion: %s\n", message.c_str());
  return kExitUsage;
}

int ServerError(const std::string& what, const absl::Status& status) {
  std::fprintf(stderr, "stylemotion: %s: %s\n", what.c_str(),
               StatusToString(status).c_str());
  return kExitServer;
}

std::string FormatFrameStyle(const v1::Frame& frame) {
  return absl::StrJoin(
      frame.style(), ",", [](std::string* out, const v1::StyleWeight& w) {
        absl::StrAppendFormat(out, "%s=%.2f", w.style(), w.weight());
      });
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const size_t k = static_cast<size_t>(q * (values.size() - 1) + 0.5);
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

// Flags shared by stream and bake, checked once.
struct CommonArgs {
  std::string model_id;
  v1::InterpolationMode mode = v1::INTERPOLATION_MODE_UNSPECIFIED;
  v1::CoordinateSystem coordinates = v1::COORDINATE_SYSTEM_NATIVE;
  std::optional<uint64_t> rng_seed;
  int gibbs = 0;
  bool raw_motion = false;
  bool hold_planted_feet = false;
  std::string seed_clip;
  int seed_offset = 0;
  absl::Duration duration;
};

std::optional<std::string> ParseCommonArgs(CommonArgs* args) {
  args->model_id = absl::GetFlag(FLAGS_model);
  if (args->model_id.empty()) return "--model is empty; name a model id";
  const std::string mode = absl::GetFlag(FLAGS_mode);
  if (!mode.empty()) {
    const auto parsed = StringToInterpolationMode(mode);
    if (!parsed) {
      return absl::StrCat("--mode=", mode,
                          " is not a mode; use multipath or label");
    }
    args->mode = *parsed;
  }
  const std::string coordinates = absl::GetFlag(FLAGS_coordinates);
  const auto parsed_coordinates = StringToCoordinateSystem(coordinates);
  if (!parsed_coordinates) {
    return absl::StrCat(
        "--coordinates=", coordinates,
        " is not a coordinate system; use native, unity or unreal");
  }
  args->coordinates = *parsed_coordinates;
  const std::string seed = absl::GetFlag(FLAGS_seed);
  if (!seed.empty()) {
    uint64_t value = 0;
    if (!absl::SimpleAtoi(seed, &value)) {
      return absl::StrCat("--seed=", seed, " is not an unsigned integer");
    }
    args->rng_seed = value;
  }
  args->gibbs = absl::GetFlag(FLAGS_gibbs);
  args->raw_motion = absl::GetFlag(FLAGS_raw_motion);
  args->hold_planted_feet = absl::GetFlag(FLAGS_hold_planted_feet);
  if (args->raw_motion && args->hold_planted_feet) {
    return std::string(
        "--hold_planted_feet is a stage of the foot-contact cleanup, which "
        "--raw_motion turns off; give one of them");
  }
  if (args->gibbs < 0) {
    return absl::StrCat("--gibbs=", args->gibbs,
                        " must be >= 0 (0: the model's default)");
  }
  args->seed_clip = absl::GetFlag(FLAGS_seed_clip);
  args->seed_offset = absl::GetFlag(FLAGS_seed_offset);
  if (args->seed_offset < 0) {
    return absl::StrCat("--seed_offset=", args->seed_offset, " must be >= 0");
  }
  args->duration = absl::GetFlag(FLAGS_duration);
  // 100 h is far beyond any server's frame limit and keeps duration * fps an
  // exact integer.
  if (args->duration < absl::ZeroDuration() ||
      args->duration > absl::Hours(100)) {
    return absl::StrCat("--duration=", absl::FormatDuration(args->duration),
                        " must be in [0, 100h] (0: until stopped)");
  }
  if (absl::GetFlag(FLAGS_server).empty()) {
    return "--server must be host:port, e.g. 127.0.0.1:50051";
  }
  if (absl::GetFlag(FLAGS_timeout) <= absl::ZeroDuration()) {
    return "--timeout must be > 0";
  }
  if (absl::GetFlag(FLAGS_bake_timeout) <= absl::ZeroDuration()) {
    return "--bake_timeout must be > 0";
  }
  return std::nullopt;
}

// The client options the flags ask for; TLS files that cannot be used are a
// usage error.
absl::StatusOr<ClientOptions> MakeClientOptions() {
  ClientOptions options;
  options.rpc_timeout = absl::GetFlag(FLAGS_timeout);
  options.bake_timeout = absl::GetFlag(FLAGS_bake_timeout);
  absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
      ChannelCredentialsFromFlags();
  if (!credentials.ok()) return credentials.status();
  options.credentials = *std::move(credentials);
  options.tls_server_name = TlsServerNameFromFlags();
  return options;
}

// Checks the schedule's styles and the mode against the model, so a typo fails
// before a session starts (the server checks again).
std::optional<std::string> CheckAgainstModel(const v1::ModelInfo& model,
                                             const StyleSchedule& schedule,
                                             v1::InterpolationMode mode) {
  for (const StyleKeyframe& key : schedule) {
    for (const auto& [name, weight] : key.weights) {
      if (std::find(model.styles().begin(), model.styles().end(), name) ==
          model.styles().end()) {
        return absl::StrCat("model ", model.id(), " has no style '", name,
                            "'; its styles are ",
                            absl::StrJoin(model.styles(), ", "));
      }
    }
  }
  if (mode != v1::INTERPOLATION_MODE_UNSPECIFIED && model.modes_size() > 0 &&
      std::find(model.modes().begin(), model.modes().end(), mode) ==
          model.modes().end()) {
    std::vector<std::string> names;
    for (int m : model.modes()) {
      names.push_back(
          InterpolationModeToString(static_cast<v1::InterpolationMode>(m)));
    }
    return absl::StrCat("model ", model.id(), " does not support --mode=",
                        InterpolationModeToString(mode), "; it supports ",
                        absl::StrJoin(names, ", "));
  }
  return std::nullopt;
}

int RunModels() {
  absl::StatusOr<ClientOptions> client_options = MakeClientOptions();
  if (!client_options.ok()) {
    return UsageError(std::string(client_options.status().message()));
  }
  StyleMotionClient client(absl::GetFlag(FLAGS_server), *client_options);
  absl::StatusOr<std::vector<v1::ModelInfo>> models = client.ListModels();
  if (!models.ok()) {
    return ServerError(
        absl::StrCat("cannot list models on ", absl::GetFlag(FLAGS_server)),
        models.status());
  }
  if (models->empty()) {
    std::printf("no models on %s\n", absl::GetFlag(FLAGS_server).c_str());
    return 0;
  }
  for (const v1::ModelInfo& model : *models) {
    std::vector<std::string> modes;
    for (int m : model.modes()) {
      modes.push_back(
          InterpolationModeToString(static_cast<v1::InterpolationMode>(m)));
    }
    std::vector<std::string> clips;
    for (const v1::SeedClipInfo& clip : model.seed_clips()) {
      clips.push_back(absl::StrCat(clip.name(), " (", clip.style(), ", ",
                                   clip.frames(), " frames)"));
    }
    std::printf("%s\n", model.id().c_str());
    std::printf("  kind:        %s\n", ModelKindToString(model.kind()));
    std::printf("  fps:         %g\n", model.fps());
    std::printf("  styles:      %s\n",
                absl::StrJoin(model.styles(), ", ").c_str());
    std::printf("  modes:       %s\n", absl::StrJoin(modes, ", ").c_str());
    std::printf("  seed clips:  %s\n", absl::StrJoin(clips, ", ").c_str());
    std::printf("  seed frames: %d, default Gibbs iterations: %d\n",
                model.seed_frames(), model.default_gibbs_iterations());
    absl::StatusOr<v1::ModelInfo> full = client.DescribeModel(model.id());
    if (full.ok()) {
      std::printf("  skeleton:    %d joints, Euler order %s\n",
                  full->skeleton().joints_size(),
                  full->skeleton().euler_order().c_str());
    }
    if (!model.provenance().empty()) {
      std::printf("  provenance:  %s\n", model.provenance().c_str());
    }
  }
  return 0;
}

// The live status line: measured fps over the last second, lateness, style.
class StreamStats {
 public:
  void Add(const v1::Frame& frame, absl::Time arrival) {
    if (frames_ == 0) first_arrival_ = arrival;
    last_arrival_ = arrival;
    ++frames_;
    recent_.push_back(arrival);
    while (recent_.size() > 1 && arrival - recent_.front() > absl::Seconds(1)) {
      recent_.pop_front();
    }
    lateness_.push_back(frame.lateness_seconds());
    max_lateness_ = std::max(max_lateness_, frame.lateness_seconds());
    style_ = FormatFrameStyle(frame);
    time_seconds_ = frame.time_seconds();
  }

  double RecentFps() const {
    if (recent_.size() < 2) return 0.0;
    return (recent_.size() - 1) /
           absl::ToDoubleSeconds(recent_.back() - recent_.front());
  }
  double OverallFps() const {
    if (frames_ < 2) return 0.0;
    return (frames_ - 1) /
           absl::ToDoubleSeconds(last_arrival_ - first_arrival_);
  }
  uint64_t frames() const { return frames_; }
  double LatenessP50() const { return Percentile(lateness_, 0.5); }
  double MaxLateness() const { return max_lateness_; }
  double wall_seconds() const {
    return frames_ ? absl::ToDoubleSeconds(last_arrival_ - first_arrival_)
                   : 0.0;
  }

  std::string Line(uint64_t frame_limit, bool fast, uint64_t held_back) const {
    std::string line =
        absl::StrFormat("t %6.2fs  frames %d", time_seconds_, frames_);
    if (frame_limit > 0) absl::StrAppend(&line, "/", frame_limit);
    absl::StrAppendFormat(&line, "  fps %5.1f", RecentFps());
    if (fast) {
      absl::StrAppend(&line, "  late -");
    } else {
      absl::StrAppendFormat(&line, "  late p50 %.1fms max %.1fms",
                            1e3 * LatenessP50(), 1e3 * max_lateness_);
    }
    if (held_back > 0) absl::StrAppend(&line, "  held back ", held_back);
    absl::StrAppend(&line, "  style ", style_);
    return line;
  }

 private:
  uint64_t frames_ = 0;
  absl::Time first_arrival_;
  absl::Time last_arrival_;
  std::deque<absl::Time> recent_;
  std::vector<double> lateness_;
  double max_lateness_ = 0.0;
  std::string style_;
  double time_seconds_ = 0.0;
};

class StatusLine {
 public:
  explicit StatusLine(bool enabled)
      : enabled_(enabled), tty_(isatty(fileno(stderr)) != 0) {}

  // Rewrites the line ~4x/s on a terminal, or prints one line per second
  // otherwise.
  void MaybeShow(const std::string& text, absl::Time now) {
    if (!enabled_ || now < next_) return;
    next_ = now + (tty_ ? absl::Milliseconds(250) : absl::Seconds(1));
    if (tty_) {
      std::fprintf(stderr, "\r%s\033[K", text.c_str());
      shown_ = true;
    } else {
      std::fprintf(stderr, "%s\n", text.c_str());
    }
    std::fflush(stderr);
  }
  // Prints a log line without mixing it into the status line.
  void Log(const std::string& text) {
    Clear();
    std::fprintf(stderr, "%s\n", text.c_str());
    next_ = absl::InfinitePast();
  }
  void Clear() {
    if (shown_) std::fprintf(stderr, "\r\033[K");
    shown_ = false;
  }

 private:
  bool enabled_;
  bool tty_;
  bool shown_ = false;
  absl::Time next_ = absl::InfinitePast();
};

// Fetches the model from the server and checks the schedule and mode against
// it. Returns 0 with *model set, or the exit code after printing the error.
int DescribeAndCheck(StyleMotionClient* client, const CommonArgs& args,
                     const StyleSchedule& schedule,
                     std::optional<v1::ModelInfo>* model) {
  const std::string server = absl::GetFlag(FLAGS_server);
  absl::StatusOr<v1::ModelInfo> described =
      client->DescribeModel(args.model_id);
  if (!described.ok()) {
    return ServerError(
        absl::StrCat("cannot describe model '", args.model_id, "' on ", server),
        described.status());
  }
  if (auto error = CheckAgainstModel(*described, schedule, args.mode)) {
    return UsageError(*error);
  }
  *model = *std::move(described);
  return 0;
}

// The frame a key at `at` applies from: the first frame at or after it, as
// the server maps bake keys (server/requests.cc), clamped so that a key far
// beyond any clip does not overflow.
uint64_t KeyFrame(absl::Duration at, double fps) {
  return static_cast<uint64_t>(std::max(
      0.0, std::ceil(std::min(absl::ToDoubleSeconds(at) * fps, 1e15) - 1e-6)));
}

// A key at or after the end of the motion would never apply: say so rather
// than drop it.
std::optional<std::string> KeyBeyondTheEnd(const StyleSchedule& schedule,
                                           absl::Duration duration) {
  for (const StyleKeyframe& key : schedule) {
    if (key.at >= duration) {
      return absl::StrCat("--at ", absl::FormatDuration(key.at),
                          " is not before the end of the motion (--duration=",
                          absl::FormatDuration(duration), ")");
    }
  }
  return std::nullopt;
}

int RunStream(const StyleSchedule& schedule) {
  CommonArgs args;
  if (auto error = ParseCommonArgs(&args)) return UsageError(*error);
  if (args.duration > absl::ZeroDuration()) {
    if (auto error = KeyBeyondTheEnd(schedule, args.duration)) {
      return UsageError(*error);
    }
  }
  const std::string record_path = absl::GetFlag(FLAGS_record);
  const bool fast = absl::GetFlag(FLAGS_fast);
  if (!record_path.empty() &&
      args.coordinates != v1::COORDINATE_SYSTEM_NATIVE) {
    return UsageError(absl::StrCat(
        "--record writes BVH, which needs --coordinates=native (got ",
        CoordinateSystemToString(args.coordinates), ")"));
  }
  if (!absl::GetFlag(FLAGS_out).empty()) {
    return UsageError(
        "--out is for bake; stream records with --record=FILE.bvh");
  }
  // Checked before streaming, not after a session that may run for hours.
  if (!record_path.empty()) {
    if (absl::Status s = CheckCanCreateFile("record", record_path); !s.ok())
      return UsageError(std::string(s.message()));
  }

  absl::StatusOr<ClientOptions> client_options = MakeClientOptions();
  if (!client_options.ok()) {
    return UsageError(std::string(client_options.status().message()));
  }
  StyleMotionClient client(absl::GetFlag(FLAGS_server), *client_options);
  std::optional<v1::ModelInfo> model;
  if (int code = DescribeAndCheck(&client, args, schedule, &model); code != 0) {
    return code;
  }
  const double fps = model->fps() > 0 ? model->fps() : 30.0;

  LiveSession::Options options;
  options.model_id = args.model_id;
  options.style = schedule.front().weights;
  options.mode = args.mode;
  options.seed_clip = args.seed_clip;
  options.seed_offset = args.seed_offset;
  options.pacing = fast ? v1::PACING_AS_FAST_AS_READ : v1::PACING_REAL_TIME;
  // At least one frame: a positive duration must not become 0, "no limit".
  options.frame_limit =
      args.duration > absl::ZeroDuration()
          ? std::max<uint64_t>(
                1, static_cast<uint64_t>(std::ceil(
                       absl::ToDoubleSeconds(args.duration) * fps - 1e-6)))
          : 0;
  options.rng_seed = args.rng_seed;
  options.coordinates = args.coordinates;
  options.gibbs_iterations = args.gibbs;
  options.raw_motion = args.raw_motion;
  options.hold_planted_feet = args.hold_planted_feet;
  absl::StatusOr<std::unique_ptr<LiveSession>> opened =
      client.OpenSession(options);
  if (!opened.ok()) return UsageError(std::string(opened.status().message()));
  LiveSession& session = **opened;

  absl::StatusOr<v1::SessionStarted> started =
      session.WaitStarted(absl::GetFlag(FLAGS_timeout));
  if (!started.ok()) {
    return ServerError(
        absl::StrCat("session on ", args.model_id, " did not start"),
        started.status());
  }
  std::fprintf(
      stderr,
      "stylemotion: session %s: %s (%s, %g fps, %s, %s), rng seed %llu, %s\n",
      started->session_id().c_str(), started->model_id().c_str(),
      ModelKindToString(started->kind()), started->fps(),
      InterpolationModeToString(started->mode()), fast ? "fast" : "real time",
      static_cast<unsigned long long>(started->rng_seed()),
      started->frame_limit() > 0
          ? absl::StrCat(started->frame_limit(), " frames").c_str()
          : "until Ctrl-C");
  std::fprintf(stderr, "stylemotion: schedule %s\n",
               FormatStyleSchedule(schedule).c_str());

  std::optional<BvhRecorder> recorder;
  if (!record_path.empty()) {
    absl::StatusOr<BvhRecorder> created =
        BvhRecorder::Create(started->skeleton(), started->fps());
    if (!created.ok()) {
      session.Cancel();
      return ServerError("cannot record this session", created.status());
    }
    recorder = *std::move(created);
  }

  struct sigaction action = {};
  action.sa_handler = OnInterrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  const double period = 1.0 / (started->fps() > 0 ? started->fps() : fps);
  StreamStats stats;
  StatusLine status_line(absl::GetFlag(FLAGS_status));
  size_t next_key = 1;
  constexpr absl::Duration kKeyLead = absl::Seconds(1);
  constexpr size_t kMaxKeysInFlight = 8;
  std::deque<uint64_t> keys_in_flight;  // at_frame of keys sent, ascending
  int handled_interrupts = 0;
  absl::Status record_error;
  // A server that stops answering (stopped, partitioned) must not hang us.
  const absl::Duration stall_timeout = absl::GetFlag(FLAGS_timeout);
  absl::Time last_frame_time = absl::Now();
  bool stalled = false;
  v1::Frame frame;
  while (true) {
    const bool got = session.NextFrame(&frame, absl::Milliseconds(50));
    const absl::Time now = absl::Now();
    if (!got && !stalled && !session.finished() &&
        now - last_frame_time > stall_timeout) {
      stalled = true;
      session.Cancel();
    }
    if (got) {
      last_frame_time = now;
      stats.Add(frame, now);
      if (recorder && record_error.ok())
        record_error = recorder->AddFrame(frame);
      // Send each key up to kKeyLead ahead, timed to its frame (the server
      // applies it exactly there, on the frame a bake would use), with at
      // most kMaxKeysInFlight waiting on the server (it refuses more than
      // 16). A key on or after the session's last frame would never apply
      // (the server refuses it): it is not sent, as a bake ignores it.
      while (!keys_in_flight.empty() && keys_in_flight.front() <= frame.index())
        keys_in_flight.pop_front();
      while (next_key < schedule.size() &&
             keys_in_flight.size() < kMaxKeysInFlight &&
             frame.time_seconds() + absl::ToDoubleSeconds(kKeyLead) >=
                 absl::ToDoubleSeconds(schedule[next_key].at) - 1e-9) {
        const StyleKeyframe& key = schedule[next_key++];
        const uint64_t at_frame = KeyFrame(key.at, 1.0 / period);
        const absl::Status sent =
            started->frame_limit() > 0 && at_frame >= started->frame_limit()
                ? absl::OutOfRangeError(absl::StrCat(
                      "frame ", at_frame, " is past the session's last frame (",
                      started->frame_limit() - 1, ")"))
                : session.SetStyle(key.weights, key.transition, at_frame);
        if (sent.ok()) keys_in_flight.push_back(at_frame);
        status_line.Log(absl::StrFormat(
            "stylemotion: %6.2fs (frame %d) style -> %s%s%s",
            absl::ToDoubleSeconds(key.at), at_frame,
            FormatStyleWeights(key.weights),
            key.transition > absl::ZeroDuration()
                ? absl::StrCat(" over ", absl::FormatDuration(key.transition))
                : "",
            sent.ok() ? ""
                      : absl::StrCat(" (not sent: ", sent.message(), ")")));
      }
    }
    const int interrupts = g_interrupts;
    if (interrupts > handled_interrupts) {
      handled_interrupts = interrupts;
      if (interrupts == 1) {
        status_line.Log("stylemotion: stopping (interrupt again to abort)");
        if (!session.Close().ok()) session.Cancel();
      } else {
        session.Cancel();
      }
    }
    status_line.MaybeShow(
        stats.Line(started->frame_limit(), fast, session.frames_held_back()),
        now);
    if (!got && session.finished()) break;
  }
  const absl::Status final_status = session.Await();
  status_line.Clear();

  int exit_code = 0;
  if (stalled) {
    std::fprintf(stderr,
                 "stylemotion: stream failed: no frame from the server for %s "
                 "(--timeout); gave up\n",
                 absl::FormatDuration(stall_timeout).c_str());
    exit_code = kExitServer;
  } else if (handled_interrupts > 1) {
    std::fprintf(stderr, "stylemotion: stream aborted (second interrupt)\n");
    exit_code = kExitInterrupted;
  } else if (!final_status.ok() &&
             !(handled_interrupts > 0 &&
               final_status.code() == absl::StatusCode::kCancelled)) {
    exit_code = ServerError("stream failed", final_status);
  }
  std::printf("streamed %llu frames of %s in %.2f s (%.1f fps measured, %s)",
              static_cast<unsigned long long>(stats.frames()),
              args.model_id.c_str(), stats.wall_seconds(), stats.OverallFps(),
              fast ? "fast" : "real time");
  if (!fast) {
    std::printf(", lateness p50 %.1f ms max %.1f ms", 1e3 * stats.LatenessP50(),
                1e3 * stats.MaxLateness());
  }
  std::printf("\n");
  if (recorder) {
    if (!record_error.ok()) {
      return ServerError("cannot record the stream", record_error);
    }
    if (recorder->num_frames() == 0) {
      std::fprintf(stderr, "stylemotion: no frames received; %s not written\n",
                   record_path.c_str());
      return exit_code ? exit_code : kExitServer;
    }
    const absl::Status written = recorder->Write(record_path);
    if (!written.ok())
      return ServerError("cannot write the recording", written);
    std::printf("recorded %d frames to %s\n", recorder->num_frames(),
                record_path.c_str());
  }
  return exit_code;
}

int RunBake(const StyleSchedule& schedule) {
  CommonArgs args;
  if (auto error = ParseCommonArgs(&args)) return UsageError(*error);
  const absl::Duration duration =
      args.duration > absl::ZeroDuration() ? args.duration : absl::Seconds(10);
  if (auto error = KeyBeyondTheEnd(schedule, duration)) {
    return UsageError(*error);
  }
  const std::string out_path = absl::GetFlag(FLAGS_out);
  if (out_path.empty()) return UsageError("bake needs --out=FILE.bvh");
  if (args.coordinates != v1::COORDINATE_SYSTEM_NATIVE) {
    return UsageError(
        absl::StrCat("bake writes BVH, which needs --coordinates=native (got ",
                     CoordinateSystemToString(args.coordinates), ")"));
  }
  if (!absl::GetFlag(FLAGS_record).empty()) {
    return UsageError("--record is for stream; bake writes --out=FILE.bvh");
  }
  if (absl::GetFlag(FLAGS_fast)) {
    return UsageError(
        "--fast is for stream; bake always runs as fast as it can");
  }
  // Checked before the bake, which may take minutes.
  if (absl::Status s = CheckCanCreateFile("out", out_path); !s.ok())
    return UsageError(std::string(s.message()));
  absl::StatusOr<ClientOptions> client_options = MakeClientOptions();
  if (!client_options.ok()) {
    return UsageError(std::string(client_options.status().message()));
  }
  StyleMotionClient client(absl::GetFlag(FLAGS_server), *client_options);
  std::optional<v1::ModelInfo> model;
  if (int code = DescribeAndCheck(&client, args, schedule, &model); code != 0) {
    return code;
  }

  BakeOptions options;
  options.model_id = args.model_id;
  options.schedule = schedule;
  options.duration = duration;
  options.mode = args.mode;
  options.seed_clip = args.seed_clip;
  options.seed_offset = args.seed_offset;
  options.rng_seed = args.rng_seed;
  options.coordinates = v1::COORDINATE_SYSTEM_NATIVE;
  options.gibbs_iterations = args.gibbs;
  options.raw_motion = args.raw_motion;
  options.hold_planted_feet = args.hold_planted_feet;
  if (absl::Status valid = Validate(options); !valid.ok()) {
    return UsageError(std::string(valid.message()));
  }
  const absl::Time start = absl::Now();
  absl::StatusOr<v1::BakeResponse> baked = client.Bake(options);
  if (!baked.ok()) return ServerError("bake failed", baked.status());
  const double seconds = absl::ToDoubleSeconds(absl::Now() - start);

  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(baked->skeleton(), baked->fps());
  if (!recorder.ok())
    return ServerError("cannot write the bake", recorder.status());
  for (const v1::Frame& frame : baked->frames()) {
    if (absl::Status added = recorder->AddFrame(frame); !added.ok()) {
      return ServerError("cannot write the bake", added);
    }
  }
  if (absl::Status written = recorder->Write(out_path); !written.ok()) {
    return ServerError("cannot write the bake", written);
  }
  std::printf(
      "baked %d frames of %s (%.2f s at %g fps, rng seed %llu) in %.2f s to "
      "%s\n",
      baked->frames_size(), baked->model_id().c_str(),
      baked->frames_size() / (baked->fps() > 0 ? baked->fps() : 1.0),
      baked->fps(), static_cast<unsigned long long>(baked->rng_seed()), seconds,
      out_path.c_str());
  return 0;
}

// abseil's flag parser exits with 1 on an unknown flag or a bad value; this
// CLI promises 2 for bad arguments, so it checks them first, by absl's rules
// (--name=value, --name value for non-bool flags, --noname for bools, "--"
// ends the flags). Command lines that read flags from elsewhere (--flagfile,
// --fromenv, --tryfromenv) or excuse unknown ones (--undefok) are left to
// absl whole. A value is checked by parsing it into its flag, which absl then
// sets again in order.
std::optional<std::string> FlagSyntaxError(const std::vector<char*>& args) {
  auto flag_name = [](absl::string_view token) {
    token.remove_prefix(token[1] == '-' ? 2 : 1);
    return token.substr(0, token.find('='));
  };
  for (size_t i = 1; i < args.size(); ++i) {
    const absl::string_view token = args[i];
    if (token == "--") break;
    if (token.size() < 2 || token[0] != '-') continue;
    const absl::string_view name = flag_name(token);
    if (name == "flagfile" || name == "fromenv" || name == "tryfromenv" ||
        name == "undefok") {
      return std::nullopt;
    }
  }
  for (size_t i = 1; i < args.size(); ++i) {
    const absl::string_view token = args[i];
    if (token == "--") break;
    if (token.size() < 2 || token[0] != '-') continue;
    const absl::string_view name = flag_name(token);
    std::optional<absl::string_view> value;
    if (const size_t eq = token.find('='); eq != absl::string_view::npos) {
      value = token.substr(eq + 1);
    }
    // absl's usage flags (--help, --helpon=...) are handled by
    // stylemotion::ParseCommandLine, outside the registry.
    if (name == "help" || name == "helpfull" || name == "helpshort" ||
        name == "helppackage" || name == "version" ||
        name == "only_check_args" || name == "helpon" || name == "helpmatch") {
      continue;
    }
    absl::CommandLineFlag* flag = absl::FindCommandLineFlag(name);
    if (flag == nullptr && absl::StartsWith(name, "no")) {
      absl::CommandLineFlag* negated =
          absl::FindCommandLineFlag(name.substr(2));
      if (negated != nullptr && negated->IsOfType<bool>()) {
        if (!value) continue;
        return absl::StrCat("--", name, "=", *value,
                            ": the negative form of --", name.substr(2),
                            " takes no value");
      }
    }
    if (flag == nullptr) {
      return absl::StrCat("unknown flag --", name, " (see --help)");
    }
    if (!value) {
      if (flag->IsOfType<bool>()) continue;
      if (i + 1 >= args.size()) {
        return absl::StrCat("--", name, " needs a value");
      }
      value = absl::string_view(args[++i]);
    }
    std::string error;
    if (!flag->ParseFrom(*value, &error)) {
      return absl::StrCat("--", name, "=", *value, ": ", error);
    }
  }
  return std::nullopt;
}

int Main(int argc, char** argv) {
  stylemotion::SetProgramUsage(kUsage, __FILE__, {TlsFlagsFile()});
  absl::StatusOr<SplitArgs> split = SplitScheduleArgs(argc, argv);
  if (!split.ok()) return UsageError(std::string(split.status().message()));
  std::vector<char*> rest = split->rest;
  if (auto error = FlagSyntaxError(rest)) return UsageError(*error);
  const std::vector<char*> positional =
      stylemotion::ParseCommandLine(static_cast<int>(rest.size()), rest.data());
  if (positional.size() < 2) {
    return UsageError("missing command: models, stream or bake (see --help)");
  }
  if (positional.size() > 2) {
    return UsageError(
        absl::StrCat("unexpected argument '", positional[2],
                     "' (weights go after --style or --at TIME)"));
  }
  const std::string command = positional[1];
  if (command == "models") {
    if (!split->schedule_tokens.empty()) {
      return UsageError("--style and --at are for stream and bake, not models");
    }
    return RunModels();
  }
  if (command == "stream" || command == "bake") {
    absl::StatusOr<StyleSchedule> schedule =
        ParseStyleSchedule(split->schedule_tokens);
    if (!schedule.ok())
      return UsageError(std::string(schedule.status().message()));
    return command == "stream" ? RunStream(*schedule) : RunBake(*schedule);
  }
  return UsageError(absl::StrCat("unknown command '", command,
                                 "'; use models, stream or bake"));
}

}  // namespace
}  // namespace stylemotion::client

int main(int argc, char** argv) {
  return stylemotion::client::Main(argc, argv);
}
