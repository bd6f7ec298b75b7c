// The `stylemotion` CLI binary against the real stylemotion-server on loopback.
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "client/client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/mocap/bvh.h"
#include "tests/client/bvh_check.h"
#include "tests/client/test_util.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = testing::ServerProcess::Start().release();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override { ASSERT_NE(server_, nullptr) << "no server"; }

  static testing::CommandResult Cli(std::vector<std::string> args) {
    args.insert(args.begin(), STYLEMOTION_CLI_PATH);
    return testing::RunCommand(args);
  }
  static std::string Server() {
    return absl::StrCat("--server=", server_->address());
  }

  static testing::ServerProcess* server_;
};

testing::ServerProcess* CliTest::server_ = nullptr;

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST_F(CliTest, ModelsPrintsEveryModel) {
  const testing::CommandResult r = Cli({"models", Server()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("default_hfcrbm"));
  EXPECT_THAT(r.out, HasSubstr("default_fcrbm"));
  EXPECT_THAT(r.out, HasSubstr("march"));
  EXPECT_THAT(r.out, HasSubstr("fps:"));
  EXPECT_THAT(r.out, HasSubstr("seed clips:"));
  EXPECT_THAT(r.out, HasSubstr("modes:"));
}

TEST_F(CliTest, StreamFastRecordMatchesTheStreamedWorldPositions) {
  const testing::CommandResult r =
      Cli({"stream", Server(), "--model=default_hfcrbm", "--style", "march=1",
           "--duration=1s", "--fast", "--seed=11", "--gibbs=10",
           "--record=cli_stream.bvh"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("recorded"));
  EXPECT_THAT(r.err, HasSubstr("session"));

  // The same session through the library, with world positions this time.
  StyleMotionClient client(server_->address());
  LiveSession::Options options;
  options.model_id = "default_hfcrbm";
  options.style = {{"march", 1.0f}};
  options.pacing = v1::PACING_AS_FAST_AS_READ;
  options.rng_seed = 11;
  options.gibbs_iterations = 10;
  options.include_world_positions = true;
  absl::StatusOr<v1::ModelInfo> model = client.DescribeModel("default_hfcrbm");
  ASSERT_TRUE(model.ok());
  options.frame_limit = static_cast<uint64_t>(std::ceil(model->fps() - 1e-6));
  auto session = client.OpenSession(options);
  ASSERT_TRUE(session.ok());
  absl::StatusOr<v1::SessionStarted> started =
      (*session)->WaitStarted(absl::Seconds(10));
  ASSERT_TRUE(started.ok()) << started.status();
  std::vector<v1::Frame> frames;
  v1::Frame frame;
  while ((*session)->NextFrame(&frame, absl::Seconds(30)))
    frames.push_back(frame);
  ASSERT_TRUE((*session)->Await().ok());
  ASSERT_EQ(frames.size(), options.frame_limit);

  const std::string text = testing::ReadFile("cli_stream.bvh");
  EXPECT_LT(testing::MaxWorldPositionError(text, started->skeleton(), frames),
            1e-3);
}

// --go_to walks a course: each point reached in turn (the server's arrival
// events), then the stream ends at its duration; bad points are usage errors.
TEST_F(CliTest, StreamGoToWalksACourse) {
  const testing::CommandResult r =
      Cli({"stream", Server(), "--style", "march=1", "--duration=25s", "--fast",
           "--seed=3", "--status=false", "--go_to=0,3;2,5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("arrived at frame"));
  EXPECT_THAT(r.err, HasSubstr("course done, 2 points reached"));

  const testing::CommandResult bad =
      Cli({"stream", Server(), "--style", "march=1", "--duration=1s", "--fast",
           "--go_to=0,nan"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--go_to: waypoint '0,nan'"));
}

// "--at T stop|start" among the style keys: sent timed to their frames, the
// server's stopped and started events logged; in a bake, the clip stands
// still between them. A course's trailing "stop" stands at its last point.
TEST_F(CliTest, StreamAndBakeStopAndStartOnTime) {
  const testing::CommandResult r =
      Cli({"stream", Server(), "--style", "march=1", "--at", "2s", "stop",
           "--at=2.5s", "sadwalk=1", "--at", "5s", "start", "--duration=7s",
           "--fast", "--seed=3", "--status=false"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("(frame 60) stop"));
  EXPECT_THAT(r.err, HasSubstr("(frame 150) start"));
  EXPECT_THAT(r.err, HasSubstr("(frame 75) style -> sadwalk=1.00"));
  EXPECT_THAT(r.err, HasSubstr("standing from frame 95"));
  EXPECT_THAT(r.err, HasSubstr("walking at its pace from frame"));

  const testing::CommandResult baked =
      Cli({"bake", Server(), "--style", "march=1", "--at", "2s", "stop",
           "--duration=5s", "--seed=3", "--out=cli_stop.bvh"});
  ASSERT_EQ(baked.exit_code, 0) << baked.err;
  absl::StatusOr<mocap::BvhClip> clip = mocap::ReadBvh("cli_stop.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status();
  ASSERT_EQ(clip->frames.rows(), 150);
  // Standing from frame 95: the root (BVH channels 0 and 2, metres) stays.
  const auto& f = clip->frames;
  EXPECT_LT(std::hypot(f(149, 0) - f(100, 0), f(149, 2) - f(100, 2)), 0.01);
  EXPECT_GT(std::hypot(f(50, 0) - f(0, 0), f(50, 2) - f(0, 2)), 0.5);

  const testing::CommandResult course =
      Cli({"stream", Server(), "--style", "march=1", "--duration=20s", "--fast",
           "--seed=3", "--status=false", "--go_to=0,3;stop"});
  ASSERT_EQ(course.exit_code, 0) << course.err;
  EXPECT_THAT(course.err, HasSubstr("; standing"));

  const testing::CommandResult unordered =
      Cli({"stream", Server(), "--style", "march=1", "--at", "3s", "stop",
           "--at", "2s", "start", "--duration=5s"});
  EXPECT_EQ(unordered.exit_code, 2);
  EXPECT_THAT(unordered.err, HasSubstr("--at 2s start is not after"));
}

TEST_F(CliTest, StreamWithAScheduleChangesStyle) {
  const testing::CommandResult r =
      Cli({"stream", Server(), "--style", "march=1", "--at", "0.3s",
           "march=0.5,quickwalk=0.5", "--at=0.6s+0.2s", "quickwalk=1",
           "--duration=1s", "--gibbs=10", "--record=cli_schedule.bvh"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Each key is timed to its frame (30 fps).
  EXPECT_THAT(r.err, HasSubstr("(frame 9) style -> march=0.50,quickwalk=0.50"));
  EXPECT_THAT(r.err,
              HasSubstr("(frame 18) style -> quickwalk=1.00 over 200ms"));
  EXPECT_THAT(r.out, HasSubstr("lateness p50"));
  absl::StatusOr<mocap::BvhClip> clip = mocap::ReadBvh("cli_schedule.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_GT(clip->frames.rows(), 20);
}

// A key inside --duration but on its last frame's far side (0.99 s of a 1 s,
// 30-frame stream falls on frame 30) would never apply: it is not sent, and
// the stream still ends well.
TEST_F(CliTest, AKeyPastTheLastFrameIsNotSent) {
  const testing::CommandResult r =
      Cli({"stream", Server(), "--style", "march=1", "--at", "990ms",
           "quickwalk=1", "--duration=1s", "--gibbs=10", "--fast"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err,
              HasSubstr("(frame 30) style -> quickwalk=1.00 (not sent: frame "
                        "30 is past the session's last frame (29))"));
}

TEST_F(CliTest, BakeWritesABvhClip) {
  const testing::CommandResult r =
      Cli({"bake", Server(), "--style", "march=1", "--at", "0.5s+0.25s",
           "quickwalk=1", "--duration=1s", "--gibbs=10", "--out=cli_bake.bvh"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("baked"));
  absl::StatusOr<mocap::BvhClip> clip = mocap::ReadBvh("cli_bake.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_NEAR(clip->frames.rows(), 1.0 / clip->frame_time, 1.0);
}

// --bake_timeout bounds the bake call: a clip that cannot be baked in time
// fails with the deadline, and the server goes on serving.
TEST_F(CliTest, ABakeThatOverrunsBakeTimeoutFailsWithTheDeadline) {
  const testing::CommandResult r =
      Cli({"bake", Server(), "--style", "march", "--duration=60s",
           "--bake_timeout=50ms", "--out=cli_bake_timeout.bvh"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("DEADLINE_EXCEEDED")) << r.err;
  const testing::CommandResult models = Cli({"models", Server()});
  EXPECT_EQ(models.exit_code, 0) << models.err;
}

struct BadArgs {
  std::vector<std::string> args;
  int exit_code;
  std::string message;
};

// A positive duration shorter than a frame still bounds the stream (it used to
// round to 0, "no limit").
TEST_F(CliTest, ATinyDurationStreamsOneFrame) {
  const testing::CommandResult r = Cli(
      {"stream", Server(), "--style", "march", "--fast", "--duration=10ns"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("streamed 1 frames")) << r.out;
}

// A server that stops answering mid-stream: the CLI gives up after --timeout
// without frames instead of waiting forever.
TEST_F(CliTest, AStreamFromAStoppedServerGivesUp) {
  std::unique_ptr<testing::ServerProcess> stopped =
      testing::ServerProcess::Start();
  ASSERT_NE(stopped, nullptr);
  std::thread stopper([&] {
    absl::SleepFor(absl::Seconds(1.5));
    kill(stopped->pid(), SIGSTOP);
  });
  const testing::CommandResult r =
      Cli({"stream", absl::StrCat("--server=", stopped->address()), "--style",
           "march", "--duration=30s", "--timeout=2s"});
  stopper.join();
  kill(stopped->pid(), SIGCONT);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("no frame from the server for 2s"))
      << r.err;
}

TEST_F(CliTest, BadArgumentsExitNonZeroWithOneClearLine) {
  const std::string server = Server();
  const std::vector<BadArgs> cases = {
      {{}, 2, "missing command"},
      {{"dance", server}, 2, "unknown command 'dance'"},
      {{"stream", server}, 2, "no style given"},
      {{"stream", server, "--style", "march=-1"}, 2, "must be finite and >= 0"},
      {{"stream", server, "--style", "march", "--at", "5s"}, 2, "--at needs"},
      {{"stream", server, "--style", "march", "--at", "2s", "quickwalk", "--at",
        "1s", "march"},
       2,
       "increasing time order"},
      {{"stream", server, "--style", "march", "--mode=sideways"},
       2,
       "--mode=sideways"},
      {{"stream", server, "--style", "march", "--coordinates=mars"},
       2,
       "--coordinates=mars"},
      {{"stream", server, "--style", "march", "--seed=abc"}, 2, "--seed=abc"},
      {{"stream", server, "--style", "march", "--gibbs=-1"}, 2, "--gibbs=-1"},
      {{"stream", server, "--style", "march", "--raw_motion",
        "--hold_planted_feet"},
       2,
       "--raw_motion turns off"},
      {{"stream", server, "--style", "march", "--coordinates=unity",
        "--record=x.bvh"},
       2,
       "needs --coordinates=native"},
      {{"stream", server, "--style", "moonwalk=1"},
       2,
       "has no style 'moonwalk'"},
      {{"stream", server, "--style", "march", "stray"},
       2,
       "unexpected argument 'stray'"},
      // Checked before streaming, not when the stream or the key gets there.
      {{"stream", server, "--style", "march",
        "--record=/nonexistent/dir/x.bvh"},
       2,
       "cannot write in '/nonexistent/dir/'"},
      {{"bake", server, "--style", "march", "--out=/nonexistent/dir/x.bvh"},
       2,
       "--out=/nonexistent/dir/x.bvh: cannot write in '/nonexistent/dir/'"},
      {{"stream", server, "--style", "march", "--at", "1s+9e18", "quickwalk"},
       2,
       "must be in [0, 3600 s]"},
      {{"stream", "--server=", "--style", "march"},
       2,
       "--server must be host:port"},
      {{"stream", server, "--style", "march", "--duration=1000h"},
       2,
       "must be in [0, 100h]"},
      {{"bake", server, "--style", "march", "--at", "12s", "quickwalk",
        "--out=x.bvh"},
       2,
       "--at 12s is not before the end of the motion (--duration=10s)"},
      {{"bake", server, "--style", "march"}, 2, "bake needs --out"},
      {{"bake", server, "--style", "march", "--bake_timeout=0s", "--out=x.bvh"},
       2,
       "--bake_timeout must be > 0"},
      {{"models", server, "--style", "march"},
       2,
       "--style and --at are for stream"},
      {{"stream", server, "--model=no_such_model", "--style", "march"},
       1,
       "NOT_FOUND"},
      {{"models", "--server=127.0.0.1:1", "--timeout=2s"}, 1, "UNAVAILABLE"},
  };
  for (const BadArgs& c : cases) {
    const testing::CommandResult r = Cli(c.args);
    const std::string what = absl::StrJoin(c.args, " ");
    EXPECT_EQ(r.exit_code, c.exit_code) << what << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << what;
    EXPECT_EQ(CountLines(r.err), 1) << what << "\n" << r.err;
  }
  // Flag syntax too is a usage error (absl's own parser would exit 1).
  const std::vector<BadArgs> flag_cases = {
      {{"models", "--bogus_flag=1"}, 2, "unknown flag --bogus_flag"},
      {{"models", "--nobogus"}, 2, "unknown flag --nobogus"},
      {{"stream", server, "--style", "march", "--duration=5q"},
       2,
       "--duration=5q: Illegal value '5q'"},
      {{"models", server, "--timeout"}, 2, "--timeout needs a value"},
      {{"stream", server, "--style", "march", "--fast=maybe"},
       2,
       "--fast=maybe"},
      {{"models", server, "--nostatus=false"},
       2,
       "the negative form of --status takes no value"},
  };
  for (const BadArgs& c : flag_cases) {
    const testing::CommandResult r = Cli(c.args);
    const std::string what = absl::StrJoin(c.args, " ");
    EXPECT_EQ(r.exit_code, c.exit_code) << what << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << what;
    EXPECT_EQ(CountLines(r.err), 1) << what << "\n" << r.err;
  }
  // Flags in both forms and negated bools still parse.
  const testing::CommandResult good = Cli(
      {"models", "--server", server_->address(), "--nostatus", "--timeout=5s"});
  EXPECT_EQ(good.exit_code, 0) << good.err;
  // --undefok excuses unknown flags, as absl does.
  const testing::CommandResult excused =
      Cli({"models", server, "--undefok=legacy_flag", "--legacy_flag=1"});
  EXPECT_EQ(excused.exit_code, 0) << excused.err;
}

}  // namespace
}  // namespace stylemotion::client
