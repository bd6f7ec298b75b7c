// The client library against the real stylemotion-server binary on loopback.
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "client/bvh_recorder.h"
#include "client/client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/bvh_check.h"
#include "tests/client/test_util.h"

namespace stylemotion::client {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

constexpr char kModel[] = "default_hfcrbm";
constexpr int kGibbs = 10;  // fast enough for tests

class SessionTest : public testing::ServerTest {
 protected:
  static LiveSession::Options FastOptions(uint64_t frames) {
    LiveSession::Options options;
    options.model_id = kModel;
    options.style = {{"march", 1.0f}};
    options.pacing = v1::PACING_AS_FAST_AS_READ;
    options.frame_limit = frames;
    options.rng_seed = 42;
    options.gibbs_iterations = kGibbs;
    return options;
  }

  // Pulls every frame until the stream ends (bounded).
  static std::vector<v1::Frame> Drain(
      LiveSession& session, absl::Duration timeout = absl::Seconds(60)) {
    std::vector<v1::Frame> frames;
    const absl::Time deadline = absl::Now() + timeout;
    v1::Frame frame;
    while (absl::Now() < deadline) {
      if (session.NextFrame(&frame, absl::Milliseconds(100))) {
        frames.push_back(frame);
      } else if (session.finished()) {
        break;
      }
    }
    EXPECT_TRUE(session.finished()) << "stream did not end within " << timeout;
    return frames;
  }

  static std::string StyleOf(const v1::Frame& frame) {
    std::string out;
    for (const v1::StyleWeight& w : frame.style()) {
      absl::StrAppend(&out, w.style(), "=", std::round(w.weight() * 100) / 100,
                      ";");
    }
    return out;
  }
};

TEST_F(SessionTest, ListModelsReturnsTheDefaultModels) {
  absl::StatusOr<std::vector<v1::ModelInfo>> models = client_->ListModels();
  ASSERT_TRUE(models.ok()) << models.status();
  std::vector<std::string> ids;
  for (const v1::ModelInfo& m : *models) ids.push_back(m.id());
  EXPECT_THAT(ids, Contains("default_hfcrbm"));
  EXPECT_THAT(ids, Contains("default_fcrbm"));
  absl::StatusOr<v1::ModelInfo> model = client_->DescribeModel(kModel);
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_THAT(model->styles(), Contains("march"));
  EXPECT_THAT(model->styles(), Contains("quickwalk"));
  EXPECT_GT(model->fps(), 0);
  EXPECT_GT(model->skeleton().joints_size(), 1);
}

TEST_F(SessionTest, DescribeUnknownModelIsNotFound) {
  absl::StatusOr<v1::ModelInfo> model = client_->DescribeModel("no_such_model");
  EXPECT_EQ(model.status().code(), absl::StatusCode::kNotFound);
}

TEST_F(SessionTest, FastSessionPullsFramesAndEndsOkAtTheFrameLimit) {
  auto session = client_->OpenSession(FastOptions(40));
  ASSERT_TRUE(session.ok()) << session.status();
  absl::StatusOr<v1::SessionStarted> started =
      (*session)->WaitStarted(absl::Seconds(10));
  ASSERT_TRUE(started.ok()) << started.status();
  EXPECT_EQ(started->model_id(), kModel);
  EXPECT_EQ(started->rng_seed(), 42u);
  const int joints = started->skeleton().joints_size();
  EXPECT_GT(joints, 1);
  const std::vector<v1::Frame> frames = Drain(**session);
  ASSERT_EQ(frames.size(), 40u);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].index(), i);
    EXPECT_EQ(frames[i].joint_rotations_size(), joints);
  }
  const absl::Status status = (*session)->Await();
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_EQ((*session)->frames_received(), 40u);
}

TEST_F(SessionTest, CallbackModeDeliversEveryFrameInOrder) {
  absl::Mutex mu;
  std::vector<uint64_t> indices;
  LiveSession::Options options = FastOptions(25);
  options.on_frame = [&](const v1::Frame& frame) {
    absl::MutexLock lock(&mu);
    indices.push_back(frame.index());
  };
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  const std::optional<absl::Status> status =
      (*session)->AwaitFor(absl::Seconds(60));
  ASSERT_TRUE(status.has_value());
  EXPECT_TRUE(status->ok()) << *status;
  absl::MutexLock lock(&mu);
  ASSERT_EQ(indices.size(), 25u);
  for (size_t i = 0; i < indices.size(); ++i) EXPECT_EQ(indices[i], i);
}

TEST_F(SessionTest, SetStyleMidStreamChangesFrameStyleFromSomeIndexOn) {
  LiveSession::Options options = FastOptions(90);
  options.max_queued_frames = 2;  // keep the server close to the reader
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  std::vector<v1::Frame> frames;
  v1::Frame frame;
  const absl::Time deadline = absl::Now() + absl::Seconds(60);
  while (absl::Now() < deadline) {
    if ((*session)->NextFrame(&frame, absl::Milliseconds(100))) {
      frames.push_back(frame);
      if (frames.size() == 20) {
        ASSERT_TRUE((*session)->SetStyle({{"quickwalk", 1.0f}}).ok());
      }
    } else if ((*session)->finished()) {
      break;
    }
  }
  ASSERT_TRUE((*session)->Await().ok());
  ASSERT_EQ(frames.size(), 90u);
  size_t first = frames.size();
  for (size_t i = 0; i < frames.size(); ++i) {
    if (StyleOf(frames[i]) == "quickwalk=1;") {
      first = i;
      break;
    }
  }
  ASSERT_LT(first, frames.size()) << "the style never changed";
  EXPECT_GE(first, 20u);
  for (size_t i = 0; i < first; ++i)
    EXPECT_EQ(StyleOf(frames[i]), "march=1;") << i;
  for (size_t i = first; i < frames.size(); ++i) {
    EXPECT_EQ(StyleOf(frames[i]), "quickwalk=1;") << i;
  }
  bool announced = false;
  for (const v1::SessionEvent& event : (*session)->TakeEvents()) {
    if (event.kind() == v1::SessionEvent::KIND_STYLE_UPDATED) {
      announced = true;
      EXPECT_EQ(event.frame_index(), first);
    }
  }
  EXPECT_TRUE(announced) << "no KIND_STYLE_UPDATED event";
}

// A timed update lands exactly on its frame (real time, so the server is
// still well before it when the update arrives).
TEST_F(SessionTest, ATimedSetStyleAppliesFromItsFrame) {
  LiveSession::Options options = FastOptions(40);
  options.pacing = v1::PACING_REAL_TIME;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  ASSERT_TRUE((*session)
                  ->SetStyle({{"quickwalk", 1.0f}}, absl::ZeroDuration(),
                             /*at_frame=*/25)
                  .ok());
  std::vector<v1::Frame> frames;
  v1::Frame frame;
  while ((*session)->NextFrame(&frame, absl::Seconds(10)))
    frames.push_back(frame);
  ASSERT_TRUE((*session)->Await().ok());
  ASSERT_EQ(frames.size(), 40u);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(StyleOf(frames[i]), i < 25 ? "march=1;" : "quickwalk=1;") << i;
  }
  int announced = 0;
  for (const v1::SessionEvent& event : (*session)->TakeEvents()) {
    if (event.kind() == v1::SessionEvent::KIND_STYLE_UPDATED) {
      ++announced;
      EXPECT_EQ(event.frame_index(), 25u);
    }
  }
  EXPECT_EQ(announced, 1);
}

TEST_F(SessionTest, RampMovesTheWeightsMonotonically) {
  LiveSession::Options options = FastOptions(60);
  options.max_queued_frames = 2;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  std::vector<v1::Frame> frames;
  v1::Frame frame;
  const absl::Time deadline = absl::Now() + absl::Seconds(60);
  while (absl::Now() < deadline) {
    if ((*session)->NextFrame(&frame, absl::Milliseconds(100))) {
      frames.push_back(frame);
      if (frames.size() == 5) {
        ASSERT_TRUE(
            (*session)->SetStyle({{"quickwalk", 1.0f}}, absl::Seconds(1)).ok());
      }
    } else if ((*session)->finished()) {
      break;
    }
  }
  ASSERT_TRUE((*session)->Await().ok());
  double previous = 0.0;
  bool moved = false;
  for (const v1::Frame& f : frames) {
    double quickwalk = 0.0;
    for (const v1::StyleWeight& w : f.style()) {
      if (w.style() == "quickwalk") quickwalk = w.weight();
    }
    EXPECT_GE(quickwalk, previous - 1e-6) << "frame " << f.index();
    if (quickwalk > 0.0 && quickwalk < 1.0) moved = true;
    previous = quickwalk;
  }
  EXPECT_TRUE(moved) << "no frame had intermediate weights";
}

TEST_F(SessionTest, CancelEndsTheCallPromptly) {
  LiveSession::Options options = FastOptions(0);
  options.pacing = v1::PACING_REAL_TIME;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::Frame frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE((*session)->NextFrame(&frame, absl::Seconds(10)));
  }
  const absl::Time start = absl::Now();
  (*session)->Cancel();
  const std::optional<absl::Status> status =
      (*session)->AwaitFor(absl::Seconds(2));
  ASSERT_TRUE(status.has_value())
      << "Await did not return within 2 s of Cancel";
  EXPECT_EQ(status->code(), absl::StatusCode::kCancelled) << *status;
  EXPECT_LT(absl::Now() - start, absl::Seconds(2));
  EXPECT_FALSE((*session)->SetStyle({{"march", 1.0f}}).ok());
}

TEST_F(SessionTest, CancelWhileTheQueueIsFullEndsPromptly) {
  LiveSession::Options options = FastOptions(0);
  options.max_queued_frames = 1;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  ASSERT_TRUE((*session)->WaitStarted(absl::Seconds(10)).ok());
  absl::SleepFor(absl::Milliseconds(300));  // the reader parks on a full queue
  (*session)->Cancel();
  const std::optional<absl::Status> status =
      (*session)->AwaitFor(absl::Seconds(2));
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->code(), absl::StatusCode::kCancelled);
}

TEST_F(SessionTest, CloseEndsWithOk) {
  LiveSession::Options options = FastOptions(0);
  options.pacing = v1::PACING_REAL_TIME;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::Frame frame;
  ASSERT_TRUE((*session)->NextFrame(&frame, absl::Seconds(10)));
  ASSERT_TRUE((*session)->Close().ok());
  EXPECT_EQ((*session)->Close().code(), absl::StatusCode::kFailedPrecondition);
  Drain(**session, absl::Seconds(10));
  const absl::Status status = (*session)->Await();
  EXPECT_TRUE(status.ok()) << status;
}

TEST_F(SessionTest, PauseAndResumeAreAccepted) {
  LiveSession::Options options = FastOptions(30);
  options.max_queued_frames = 2;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::Frame frame;
  ASSERT_TRUE((*session)->NextFrame(&frame, absl::Seconds(10)));
  EXPECT_TRUE((*session)->Pause().ok());
  EXPECT_TRUE((*session)->Resume().ok());
  const std::vector<v1::Frame> rest = Drain(**session);
  EXPECT_EQ(rest.size(), 29u);
  EXPECT_TRUE((*session)->Await().ok());
}

TEST_F(SessionTest, BadRequestsEndWithTheServersStatus) {
  LiveSession::Options options = FastOptions(10);
  options.model_id = "no_such_model";
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok());
  EXPECT_EQ((*session)->WaitStarted(absl::Seconds(10)).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ((*session)->Await().code(), absl::StatusCode::kNotFound);

  options = FastOptions(10);
  options.style = {{"moonwalk", 1.0f}};
  session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok());
  const absl::Status status = (*session)->Await();
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound) << status;
  EXPECT_THAT(std::string(status.message()), HasSubstr("moonwalk"));
}

TEST_F(SessionTest, OptionsAreValidatedBeforeTheCall) {
  LiveSession::Options options = FastOptions(10);
  options.style = {{"march", -1.0f}};
  EXPECT_EQ(client_->OpenSession(options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options = FastOptions(10);
  options.model_id.clear();
  EXPECT_THAT(std::string(client_->OpenSession(options).status().message()),
              HasSubstr("model_id"));
  options = FastOptions(10);
  options.gibbs_iterations = -2;
  EXPECT_THAT(std::string(client_->OpenSession(options).status().message()),
              HasSubstr("gibbs_iterations"));
}

TEST_F(SessionTest, EveryBadOptionIsNamedBeforeTheCall) {
  struct Case {
    std::string field;
    std::function<void(LiveSession::Options*)> edit;
  };
  for (const Case& c : std::vector<Case>{
           {"mode",
            [](LiveSession::Options* o) {
              o->mode = static_cast<v1::InterpolationMode>(17);
            }},
           {"pacing",
            [](LiveSession::Options* o) {
              o->pacing = static_cast<v1::Pacing>(17);
            }},
           {"coordinates",
            [](LiveSession::Options* o) {
              o->coordinates = static_cast<v1::CoordinateSystem>(17);
            }},
           {"seed_offset",
            [](LiveSession::Options* o) { o->seed_offset = -1; }},
           {"hold_planted_feet",
            [](LiveSession::Options* o) {
              o->raw_motion = true;
              o->hold_planted_feet = true;
            }},
           {"max_queued_frames",
            [](LiveSession::Options* o) { o->max_queued_frames = 0; }},
           {"deadline",
            [](LiveSession::Options* o) {
              o->deadline = absl::ZeroDuration();
            }},
       }) {
    SCOPED_TRACE(c.field);
    LiveSession::Options options = FastOptions(10);
    c.edit(&options);
    const absl::Status status = client_->OpenSession(options).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_THAT(std::string(status.message()),
                HasSubstr("LiveSession::Options::" + c.field));
  }

  struct BakeCase {
    std::string field;
    std::function<void(BakeOptions*)> edit;
  };
  for (const BakeCase& c : std::vector<BakeCase>{
           {"model_id", [](BakeOptions* o) { o->model_id.clear(); }},
           {"schedule", [](BakeOptions* o) { o->schedule.clear(); }},
           {"duration",
            [](BakeOptions* o) { o->duration = absl::ZeroDuration(); }},
           {"duration",
            [](BakeOptions* o) { o->duration = absl::InfiniteDuration(); }},
           {"seed_offset", [](BakeOptions* o) { o->seed_offset = -3; }},
           {"gibbs_iterations",
            [](BakeOptions* o) { o->gibbs_iterations = -1; }},
           {"hold_planted_feet",
            [](BakeOptions* o) {
              o->raw_motion = true;
              o->hold_planted_feet = true;
            }},
       }) {
    SCOPED_TRACE(c.field);
    BakeOptions options;
    options.model_id = kModel;
    options.schedule = {
        {absl::ZeroDuration(), {{"march", 1.0f}}, absl::ZeroDuration()}};
    ASSERT_TRUE(Validate(options).ok()) << Validate(options);
    c.edit(&options);
    const absl::Status status = client_->Bake(options).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_THAT(std::string(status.message()),
                HasSubstr("BakeOptions::" + c.field));
  }
}

TEST_F(SessionTest, ABadSetStyleIsRefusedAndTheSessionStreamsOn) {
  LiveSession::Options options = FastOptions(0);
  options.pacing = v1::PACING_REAL_TIME;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::Frame frame;
  ASSERT_TRUE((*session)->NextFrame(&frame, absl::Seconds(10)));
  for (const auto& [weights, transition] :
       std::vector<std::pair<StyleWeights, absl::Duration>>{
           {{{"march", -1.0f}}, absl::ZeroDuration()},
           {{{"march", std::nanf("")}}, absl::ZeroDuration()},
           {{}, absl::ZeroDuration()},
           {{{"march", 1.0f}}, absl::Seconds(-1)},
           {{{"march", 1.0f}}, absl::InfiniteDuration()},
       }) {
    const absl::Status status = (*session)->SetStyle(weights, transition);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_THAT(std::string(status.message()), HasSubstr("SetStyle"));
  }
  // Nothing bad was sent: the session still streams, and closes with OK.
  const uint64_t before = frame.index();
  ASSERT_TRUE((*session)->NextFrame(&frame, absl::Seconds(10)));
  EXPECT_GT(frame.index(), before);
  ASSERT_TRUE((*session)->Close().ok());
  const absl::Status late = (*session)->SetStyle({{"quickwalk", 1.0f}});
  EXPECT_EQ(late.code(), absl::StatusCode::kFailedPrecondition) << late;
  EXPECT_THAT(std::string(late.message()), HasSubstr("closed"));
  Drain(**session, absl::Seconds(10));
  EXPECT_TRUE((*session)->Await().ok());
}

// An engine seeds a session with its own motion (the channels of exp-map
// frames it recorded): the session starts from it.
TEST_F(SessionTest, SeedFramesFromTheCallerStartTheSession) {
  LiveSession::Options record = FastOptions(24);
  record.include_exp_map = true;
  auto source = client_->OpenSession(record);
  ASSERT_TRUE(source.ok()) << source.status();
  const std::vector<v1::Frame> recorded = Drain(**source);
  ASSERT_EQ(recorded.size(), 24u);
  ASSERT_TRUE((*source)->Await().ok());

  LiveSession::Options seeded = FastOptions(12);
  seeded.seed_clip = "no_such_clip";  // ignored when frames are given
  for (const v1::Frame& f : recorded) {
    v1::PoseFrame pose;
    *pose.mutable_channels() = f.exp_map();
    seeded.seed_frames.push_back(pose);
  }
  seeded.include_exp_map = true;
  auto session = client_->OpenSession(seeded);
  ASSERT_TRUE(session.ok()) << session.status();
  const std::vector<v1::Frame> frames = Drain(**session);
  ASSERT_TRUE((*session)->Await().ok()) << (*session)->Await();
  ASSERT_EQ(frames.size(), 12u);
  // The pose goes on from the seed's last frame: its first frame is as close
  // to it as one recorded frame is to the next. (Joint channels only: the
  // root's ground position and heading restart at the origin.)
  auto pose_distance = [](const v1::Frame& a, const v1::Frame& b) {
    double sum = 0;
    for (int c = 6; c < a.exp_map_size(); ++c) {
      sum += std::pow(a.exp_map(c) - b.exp_map(c), 2);
    }
    return std::sqrt(sum);
  };
  std::vector<double> steps;
  for (size_t t = 1; t < recorded.size(); ++t) {
    steps.push_back(pose_distance(recorded[t], recorded[t - 1]));
  }
  std::sort(steps.begin(), steps.end());
  const double median_step = steps[steps.size() / 2];
  EXPECT_LT(pose_distance(frames[0], recorded.back()), 2 * median_step);
  // And not just any pose of the walk: half a second back is much further.
  EXPECT_GT(pose_distance(frames[0], recorded[recorded.size() - 15]),
            4 * median_step);

  // Too few frames: the server's message, through the client.
  seeded.seed_frames.resize(1);
  session = client_->OpenSession(seeded);
  ASSERT_TRUE(session.ok());
  const absl::Status status = (*session)->Await();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
  EXPECT_THAT(std::string(status.message()), HasSubstr("seed.frames"));
}

TEST_F(SessionTest, SameSeedGivesIdenticalFrames) {
  std::vector<std::vector<v1::Frame>> runs;
  for (int run = 0; run < 2; ++run) {
    auto session = client_->OpenSession(FastOptions(15));
    ASSERT_TRUE(session.ok());
    runs.push_back(Drain(**session));
    ASSERT_TRUE((*session)->Await().ok());
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (size_t i = 0; i < runs[0].size(); ++i) {
    EXPECT_EQ(runs[0][i].SerializeAsString(), runs[1][i].SerializeAsString())
        << i;
  }
}

TEST_F(SessionTest, BakeReturnsAClipThatRecordsToBvh) {
  BakeOptions options;
  options.model_id = kModel;
  options.schedule = {
      {absl::ZeroDuration(), {{"march", 1.0f}}, absl::ZeroDuration()},
      {absl::Milliseconds(500), {{"quickwalk", 1.0f}}, absl::ZeroDuration()}};
  options.duration = absl::Seconds(1);
  options.rng_seed = 3;
  options.gibbs_iterations = kGibbs;
  options.include_world_positions = true;
  absl::StatusOr<v1::BakeResponse> baked = client_->Bake(options);
  ASSERT_TRUE(baked.ok()) << baked.status();
  EXPECT_NEAR(baked->frames_size(), baked->fps(), 1.0);
  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(baked->skeleton(), baked->fps());
  ASSERT_TRUE(recorder.ok()) << recorder.status();
  for (const v1::Frame& frame : baked->frames())
    ASSERT_TRUE(recorder->AddFrame(frame).ok());
  const std::vector<v1::Frame> frames(baked->frames().begin(),
                                      baked->frames().end());
  EXPECT_LT(testing::MaxWorldPositionError(recorder->Format(),
                                           baked->skeleton(), frames),
            1e-3);
  EXPECT_EQ(StyleOf(frames.front()), "march=1;");
  EXPECT_EQ(StyleOf(frames.back()), "quickwalk=1;");
}

TEST_F(SessionTest, StreamedFramesRecordToBvhMatchingWorldPositions) {
  LiveSession::Options options = FastOptions(30);
  options.include_world_positions = true;
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok());
  absl::StatusOr<v1::SessionStarted> started =
      (*session)->WaitStarted(absl::Seconds(10));
  ASSERT_TRUE(started.ok()) << started.status();
  const std::vector<v1::Frame> frames = Drain(**session);
  ASSERT_TRUE((*session)->Await().ok());
  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(started->skeleton(), started->fps());
  ASSERT_TRUE(recorder.ok()) << recorder.status();
  for (const v1::Frame& frame : frames)
    ASSERT_TRUE(recorder->AddFrame(frame).ok());
  EXPECT_LT(testing::MaxWorldPositionError(recorder->Format(),
                                           started->skeleton(), frames),
            1e-3);
}

}  // namespace
}  // namespace stylemotion::client
