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
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/reflection.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "client/bvh_recorder.h"
#include "client/cli_checks.h"
#include "client/cli_usage.h"
#include "client/client.h"
#include "client/gltf_writer.h"
#include "client/goal_schedule.h"
#include "client/stream_status.h"
#include "client/style_schedule.h"
#include "client/style_sender.h"
#include "client/tls_flags.h"
#include "client/types.h"
#include "client/vmc_sender.h"
#include "client/waypoint_course.h"
#include "common/file_util.h"
#include "common/program_usage.h"
#include "common/status_macros.h"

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
ABSL_FLAG(std::string, gltf, "",
          "bake: also (or instead of --out) write binary glTF 2.0 (.glb)");
ABSL_FLAG(std::string, rig, "model",
          "stream, bake: the skeleton frames pose: model (CMU's) or humanoid "
          "(T-pose, Unity's bone names); vmc always sends the humanoid");
ABSL_FLAG(std::string, to, "127.0.0.1:39539",
          "vmc: the VMC receiver (host:port; 39539 is the VMC default)");
ABSL_FLAG(bool, vmc_world_check, false,
          "vmc: also send /StyleMotion/Bone/World, the server's world "
          "position of each bone, for a receiver to check its rebuild");
ABSL_FLAG(std::string, go_to, "",
          "stream: walk a course of ground points 'x,z;x,z;...' in the "
          "session's coordinates ((x, y) for unreal), each after the last is "
          "reached; a last item 'stop' stands at the last point");

namespace stylemotion::client {
namespace {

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

// Flags shared by stream and bake, checked once.
struct CommonArgs {
  std::string model_id;
  v1::InterpolationMode mode = v1::INTERPOLATION_MODE_UNSPECIFIED;
  v1::CoordinateSystem coordinates = v1::COORDINATE_SYSTEM_NATIVE;
  std::optional<uint64_t> rng_seed;
  int gibbs = 0;
  bool raw_motion = false;
  bool hold_planted_feet = false;
  v1::Rig rig = v1::RIG_MODEL;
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
  const std::string rig = absl::GetFlag(FLAGS_rig);
  if (rig != "model" && rig != "humanoid") {
    return absl::StrCat("--rig=", rig, " is not a rig; use model or humanoid");
  }
  args->rig = rig == "humanoid" ? v1::RIG_HUMANOID : v1::RIG_MODEL;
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
  absl::StatusOr<std::string> token = BearerTokenFromFlags();
  if (!token.ok()) return token.status();
  options.bearer_token = *std::move(token);
  return options;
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
    absl::StatusOr<v1::ModelInfo> full = client.DescribeModel(model.id());
    PrintModelInfo(model, full.ok() ? &*full : nullptr);
  }
  return 0;
}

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

// What `stream` was asked for, checked before anything is sent.
struct StreamPlan {
  CommonArgs args;
  std::string record_path;
  bool fast = false;
  std::optional<WaypointCourse> course;  // --go_to
  std::vector<GoalKeyframe> goal_keys;   // --at T stop|start
  bool vmc = false;                      // the `vmc` command: --to gets VMC
};

// Parses and checks the flags; 0 or the exit code of a usage error.
int PlanStream(const StyleSchedule& schedule, StreamPlan* plan) {
  CommonArgs& args = plan->args;
  if (auto error = ParseCommonArgs(&args)) return UsageError(*error);
  if (args.duration > absl::ZeroDuration()) {
    if (auto error = KeyBeyondTheEnd(schedule, args.duration)) {
      return UsageError(*error);
    }
  }
  if (plan->vmc) {
    args.coordinates = v1::COORDINATE_SYSTEM_UNITY;
    args.rig = v1::RIG_HUMANOID;
  }
  plan->record_path = absl::GetFlag(FLAGS_record);
  plan->fast = absl::GetFlag(FLAGS_fast);
  if (const std::string go_to = absl::GetFlag(FLAGS_go_to); !go_to.empty()) {
    absl::StatusOr<WaypointCourse> course =
        WaypointCourse::Parse(go_to, args.coordinates);
    if (!course.ok()) {
      return UsageError(absl::StrCat("--go_to: ", course.status().message()));
    }
    if (args.raw_motion) {
      return UsageError("--go_to steers the served cleanup; drop --raw_motion");
    }
    plan->course = *std::move(course);
  }
  if (!plan->record_path.empty() &&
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
  if (!plan->record_path.empty()) {
    if (absl::Status s = CheckCanCreateFile("record", plan->record_path);
        !s.ok())
      return UsageError(std::string(s.message()));
  }
  return 0;
}

LiveSession::Options SessionOptionsOf(const StreamPlan& plan,
                                      const StyleSchedule& schedule,
                                      double fps) {
  const CommonArgs& args = plan.args;
  LiveSession::Options options;
  options.model_id = args.model_id;
  options.style = schedule.front().weights;
  options.mode = args.mode;
  options.seed_clip = args.seed_clip;
  options.seed_offset = args.seed_offset;
  options.pacing =
      plan.fast ? v1::PACING_AS_FAST_AS_READ : v1::PACING_REAL_TIME;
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
  options.rig = args.rig;
  if (plan.course.has_value()) options.goal = plan.course->First();
  options.include_world_positions =
      plan.vmc && absl::GetFlag(FLAGS_vmc_world_check);
  return options;
}

// How a stream's frame loop ended.
struct StreamOutcome {
  StreamStats stats;
  bool stalled = false;  // no frame for --timeout
  int interrupts = 0;    // Ctrl-Cs handled
  absl::Status record_error;
  absl::Status final_status;  // the session's
};

// Reads frames until the session ends, recording them and sending the
// schedule's keys on time; Ctrl-C closes (twice: cancels).
StreamOutcome StreamFrames(LiveSession& session,
                           const v1::SessionStarted& started, double fps,
                           const StyleSchedule& schedule,
                           const StreamPlan& plan, BvhRecorder* recorder,
                           VmcSender* vmc) {
  const bool fast = plan.fast;
  std::optional<WaypointCourse> course = plan.course;
  struct sigaction action = {};
  action.sa_handler = OnInterrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  StreamOutcome outcome;
  ScheduledStyleSender sender(schedule, started.fps() > 0 ? started.fps() : fps,
                              started.frame_limit());
  const auto send = [&session](const StyleWeights& weights,
                               absl::Duration transition, uint64_t at_frame) {
    return session.SetStyle(weights, transition, at_frame);
  };
  ScheduledGoalSender goal_sender(plan.goal_keys,
                                  started.fps() > 0 ? started.fps() : fps);
  StatusLine status_line(absl::GetFlag(FLAGS_status));
  // A server that stops answering (stopped, partitioned) must not hang us.
  const absl::Duration stall_timeout = absl::GetFlag(FLAGS_timeout);
  absl::Time last_frame_time = absl::Now();
  v1::Frame frame;
  while (true) {
    const bool got = session.NextFrame(&frame, absl::Milliseconds(50));
    const absl::Time now = absl::Now();
    if (!got && !outcome.stalled && !session.finished() &&
        now - last_frame_time > stall_timeout) {
      outcome.stalled = true;
      session.Cancel();
    }
    if (got) {
      last_frame_time = now;
      outcome.stats.Add(frame, now);
      if (recorder != nullptr && outcome.record_error.ok())
        outcome.record_error = recorder->AddFrame(frame);
      if (vmc != nullptr && outcome.record_error.ok())
        outcome.record_error = vmc->Send(frame);
      for (const auto& sent :
           sender.OnFrame(frame.index(), frame.time_seconds(), send))
        LogSent(sent, &status_line);
      SendGoalKeys(session, frame, &goal_sender, &status_line);
    }
    FollowCourse(session, got ? &frame : nullptr, &course, &status_line);
    const int interrupts = g_interrupts;
    if (interrupts > outcome.interrupts) {
      outcome.interrupts = interrupts;
      if (interrupts == 1) {
        status_line.Log("stylemotion: stopping (interrupt again to abort)");
        if (!session.Close().ok()) session.Cancel();
      } else {
        session.Cancel();
      }
    }
    status_line.MaybeShow(outcome.stats.Line(started.frame_limit(), fast,
                                             session.frames_held_back()),
                          now);
    if (!got && session.finished()) break;
  }
  outcome.final_status = session.Await();
  status_line.Clear();
  return outcome;
}

// Prints the summary, writes the recording; the exit code.
int ReportStream(const StreamOutcome& outcome, const StreamPlan& plan,
                 BvhRecorder* recorder) {
  int exit_code = 0;
  if (outcome.stalled) {
    std::fprintf(stderr,
                 "stylemotion: stream failed: no frame from the server for %s "
                 "(--timeout); gave up\n",
                 absl::FormatDuration(absl::GetFlag(FLAGS_timeout)).c_str());
    exit_code = kExitServer;
  } else if (outcome.interrupts > 1) {
    std::fprintf(stderr, "stylemotion: stream aborted (second interrupt)\n");
    exit_code = kExitInterrupted;
  } else if (!outcome.final_status.ok() &&
             !(outcome.interrupts > 0 &&
               outcome.final_status.code() == absl::StatusCode::kCancelled)) {
    exit_code = ServerError("stream failed", outcome.final_status);
  }
  const StreamStats& stats = outcome.stats;
  std::printf("streamed %llu frames of %s in %.2f s (%.1f fps measured, %s)",
              static_cast<unsigned long long>(stats.frames()),
              plan.args.model_id.c_str(), stats.wall_seconds(),
              stats.OverallFps(), plan.fast ? "fast" : "real time");
  if (!plan.fast) {
    std::printf(", lateness p50 %.1f ms max %.1f ms", 1e3 * stats.LatenessP50(),
                1e3 * stats.MaxLateness());
  }
  std::printf("\n");
  if (recorder == nullptr) return exit_code;
  if (!outcome.record_error.ok()) {
    return ServerError("cannot record the stream", outcome.record_error);
  }
  if (recorder->num_frames() == 0) {
    std::fprintf(stderr, "stylemotion: no frames received; %s not written\n",
                 plan.record_path.c_str());
    return exit_code ? exit_code : kExitServer;
  }
  const absl::Status written = recorder->Write(plan.record_path);
  if (!written.ok()) return ServerError("cannot write the recording", written);
  std::printf("recorded %d frames to %s\n", recorder->num_frames(),
              plan.record_path.c_str());
  return exit_code;
}

int RunStream(const StyleSchedule& schedule,
              std::vector<GoalKeyframe> goal_keys, bool send_vmc) {
  StreamPlan plan;
  plan.goal_keys = std::move(goal_keys);
  plan.vmc = send_vmc;
  if (int code = PlanStream(schedule, &plan); code != 0) return code;
  absl::StatusOr<ClientOptions> client_options = MakeClientOptions();
  if (!client_options.ok()) {
    return UsageError(std::string(client_options.status().message()));
  }
  StyleMotionClient client(absl::GetFlag(FLAGS_server), *client_options);
  std::optional<v1::ModelInfo> model;
  if (int code = DescribeAndCheck(&client, plan.args, schedule, &model);
      code != 0) {
    return code;
  }
  const double fps = model->fps() > 0 ? model->fps() : 30.0;
  absl::StatusOr<std::unique_ptr<LiveSession>> opened =
      client.OpenSession(SessionOptionsOf(plan, schedule, fps));
  if (!opened.ok()) return UsageError(std::string(opened.status().message()));
  LiveSession& session = **opened;
  absl::StatusOr<v1::SessionStarted> started =
      session.WaitStarted(absl::GetFlag(FLAGS_timeout));
  if (!started.ok()) {
    return ServerError(
        absl::StrCat("session on ", plan.args.model_id, " did not start"),
        started.status());
  }
  PrintStarted(*started, plan.fast, schedule);
  std::optional<BvhRecorder> recorder;
  if (!plan.record_path.empty()) {
    absl::StatusOr<BvhRecorder> created =
        BvhRecorder::Create(started->skeleton(), started->fps());
    if (!created.ok()) {
      session.Cancel();
      return ServerError("cannot record this session", created.status());
    }
    recorder = *std::move(created);
  }
  BvhRecorder* recording = recorder ? &*recorder : nullptr;
  std::optional<VmcSender> vmc;
  if (plan.vmc) {
    absl::StatusOr<VmcSender> opened_vmc =
        VmcSender::Open(absl::GetFlag(FLAGS_to), started->skeleton(),
                        absl::GetFlag(FLAGS_vmc_world_check));
    if (!opened_vmc.ok()) {
      session.Cancel();
      return UsageError(std::string(opened_vmc.status().message()));
    }
    vmc.emplace(*std::move(opened_vmc));
  }
  const StreamOutcome outcome = StreamFrames(
      session, *started, fps, schedule, plan, recording, vmc ? &*vmc : nullptr);
  if (vmc) {
    std::fprintf(stderr, "stylemotion: sent %lld frames as VMC to %s\n",
                 static_cast<long long>(vmc->frames_sent()),
                 absl::GetFlag(FLAGS_to).c_str());
  }
  return ReportStream(outcome, plan, recording);
}

// The bake's frames as BVH (`bvh_path`) and glTF (`gltf_path`); either may be
// empty.
absl::Status WriteBake(const v1::BakeResponse& baked,
                       const std::string& bvh_path,
                       const std::string& gltf_path) {
  if (!gltf_path.empty()) {
    RETURN_IF_ERROR(WriteGlb(baked.skeleton(), baked.frames(), baked.fps(),
                             baked.model_id(), gltf_path));
  }
  if (bvh_path.empty()) return absl::OkStatus();
  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(baked.skeleton(), baked.fps());
  if (!recorder.ok()) return recorder.status();
  for (const v1::Frame& frame : baked.frames()) {
    RETURN_IF_ERROR(recorder->AddFrame(frame));
  }
  return recorder->Write(bvh_path);
}

int RunBake(const StyleSchedule& schedule,
            const std::vector<GoalKeyframe>& goal_keys) {
  CommonArgs args;
  if (auto error = ParseCommonArgs(&args)) return UsageError(*error);
  const absl::Duration duration =
      args.duration > absl::ZeroDuration() ? args.duration : absl::Seconds(10);
  if (auto error = KeyBeyondTheEnd(schedule, duration)) {
    return UsageError(*error);
  }
  const std::string out_path = absl::GetFlag(FLAGS_out);
  const std::string gltf_path = absl::GetFlag(FLAGS_gltf);
  if (out_path.empty() && gltf_path.empty()) {
    return UsageError("bake needs --out=FILE.bvh or --gltf=FILE.glb");
  }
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
  for (const auto& [flag, path] :
       {std::pair{"out", out_path}, {"gltf", gltf_path}}) {
    if (path.empty()) continue;
    if (absl::Status s = CheckCanCreateFile(flag, path); !s.ok())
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
  options.rig = args.rig;
  for (const GoalKeyframe& key : goal_keys)
    options.goals.push_back({key.at, key.goal});
  if (absl::Status valid = Validate(options); !valid.ok()) {
    return UsageError(std::string(valid.message()));
  }
  const absl::Time start = absl::Now();
  absl::StatusOr<v1::BakeResponse> baked = client.Bake(options);
  if (!baked.ok()) return ServerError("bake failed", baked.status());
  const double seconds = absl::ToDoubleSeconds(absl::Now() - start);

  if (absl::Status written = WriteBake(*baked, out_path, gltf_path);
      !written.ok()) {
    return ServerError("cannot write the bake", written);
  }
  std::printf(
      "baked %d frames of %s (%.2f s at %g fps, rng seed %llu) in %.2f s to "
      "%s\n",
      baked->frames_size(), baked->model_id().c_str(),
      baked->frames_size() / (baked->fps() > 0 ? baked->fps() : 1.0),
      baked->fps(), static_cast<unsigned long long>(baked->rng_seed()), seconds,
      absl::StrCat(out_path,
                   out_path.empty() || gltf_path.empty() ? "" : " and ",
                   gltf_path)
          .c_str());
  return 0;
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
    return UsageError(
        "missing command: models, stream, bake or vmc (see --help)");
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
  if (command == "stream" || command == "bake" || command == "vmc") {
    absl::StatusOr<std::vector<GoalKeyframe>> goal_keys =
        TakeGoalKeys(&split->schedule_tokens);
    if (!goal_keys.ok())
      return UsageError(std::string(goal_keys.status().message()));
    absl::StatusOr<StyleSchedule> schedule =
        ParseStyleSchedule(split->schedule_tokens);
    if (!schedule.ok())
      return UsageError(std::string(schedule.status().message()));
    if (command == "bake") return RunBake(*schedule, *goal_keys);
    return RunStream(*schedule, *std::move(goal_keys), command == "vmc");
  }
  return UsageError(absl::StrCat("unknown command '", command,
                                 "'; use models, stream, bake or vmc"));
}

}  // namespace
}  // namespace stylemotion::client

int main(int argc, char** argv) {
  return stylemotion::client::Main(argc, argv);
}
