// Steering through the client library against the real stylemotion-server
// binary: a course walked goal by goal (in Unity coordinates, so the server's
// conversion is part of it) with a style change mid-turn, ending standing at
// its last point; the events a goal gets; timed stops and starts; and bad
// goals refused by event while the session goes on.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "client/client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

class SteeringSessionTest : public testing::ServerTest {
 protected:
  static LiveSession::Options Options(uint64_t frames) {
    LiveSession::Options options;
    options.model_id = "default_hfcrbm";
    options.style = {{"march", 1.0f}};
    options.pacing = v1::PACING_AS_FAST_AS_READ;
    options.frame_limit = frames;
    options.rng_seed = 3;
    options.coordinates = v1::COORDINATE_SYSTEM_UNITY;
    return options;
  }
  // Events received so far, appended to `events`.
  static void Collect(LiveSession& session,
                      std::vector<v1::SessionEvent>* events) {
    for (v1::SessionEvent& e : session.TakeEvents()) events->push_back(e);
  }
};

double GroundDistance(const v1::Vec3& a, double x, double z) {
  return std::hypot(a.x() - x, a.z() - z);
}

TEST_F(SteeringSessionTest, WalksACourseGoalByGoalWithAStyleChangeMidTurn) {
  // Unity: x is native -x, z native z (metres). 3-5 m legs with turns.
  const std::vector<std::pair<double, double>> course = {
      {0, 4}, {-3, 7}, {-6, 4}, {-3, 1}};
  const auto goal_of = [&course](size_t i) {
    const auto& [x, z] = course[i];
    // The last point: stop and stand there.
    return i + 1 == course.size() ? WalkToAndStop(x, 0, z) : WalkTo(x, 0, z);
  };
  LiveSession::Options options = Options(3000);
  options.goal = goal_of(0);
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  ASSERT_TRUE((*session)->WaitStarted(absl::Seconds(20)).ok());
  std::vector<v1::SessionEvent> events;
  size_t next = 0, arrivals = 0;
  bool style_changed = false, saw_turning = false;
  std::vector<double> arrival_distances;
  v1::Frame frame;
  const absl::Time deadline = absl::Now() + absl::Seconds(120);
  while (arrivals < course.size() && absl::Now() < deadline &&
         !(*session)->finished()) {
    if (!(*session)->NextFrame(&frame, absl::Milliseconds(200))) continue;
    if (frame.locomotion() == v1::Frame::LOCOMOTION_TURNING) {
      saw_turning = true;
      if (!style_changed && next == 1) {  // mid-turn toward the second point
        ASSERT_TRUE((*session)
                        ->SetStyle({{"sadwalk", 0.5f}, {"march", 0.5f}},
                                   absl::Seconds(1))
                        .ok());
        style_changed = true;
      }
    }
    Collect(**session, &events);
    if (frame.goal_arrived()) {
      arrival_distances.push_back(GroundDistance(
          frame.root_position(), course[next].first, course[next].second));
      ++arrivals;
      ++next;
      if (next < course.size()) {
        ASSERT_TRUE((*session)->SetGoal(goal_of(next)).ok());
      } else {
        EXPECT_EQ(frame.locomotion(), v1::Frame::LOCOMOTION_STANDING);
      }
    }
  }
  // Standing at the end: two more seconds without moving.
  ASSERT_EQ(arrivals, course.size());
  const v1::Vec3 stood = frame.root_position();
  for (int t = 0; t < 60;) {
    if (!(*session)->NextFrame(&frame, absl::Milliseconds(200))) continue;
    ++t;
    EXPECT_EQ(frame.locomotion(), v1::Frame::LOCOMOTION_STANDING);
    EXPECT_LT(GroundDistance(frame.root_position(), stood.x(), stood.z()),
              0.01);
  }
  Collect(**session, &events);
  (*session)->Cancel();
  // Each arrival was told as an event too, naming its frame.
  int arrived_events = 0, accepted_events = 0, stopped_events = 0;
  for (const v1::SessionEvent& e : events) {
    if (e.kind() == v1::SessionEvent::KIND_GOAL_ARRIVED) ++arrived_events;
    if (e.kind() == v1::SessionEvent::KIND_GOAL_ACCEPTED) ++accepted_events;
    if (e.kind() == v1::SessionEvent::KIND_STOPPED) ++stopped_events;
  }
  EXPECT_EQ(arrived_events, static_cast<int>(course.size()));
  EXPECT_EQ(accepted_events, static_cast<int>(course.size()));
  EXPECT_EQ(stopped_events, 1);
  EXPECT_TRUE(style_changed);
  EXPECT_TRUE(saw_turning);
  // Walking on, each arrival is within the radius; the stop comes to rest
  // near the last point (it begins a stop's distance before it).
  for (size_t i = 0; i + 1 < arrival_distances.size(); ++i) {
    EXPECT_LE(arrival_distances[i], 0.25 + 1e-3) << i;
  }
  EXPECT_LE(arrival_distances.back(), 0.5);
}

// "--at T stop", "--at T start" as a stream sends them: timed goals land on
// their frames; the frames say stopping, standing, starting; the events name
// the moments.
TEST_F(SteeringSessionTest, TimedStopAndStartLandOnTheirFrames) {
  auto session = client_->OpenSession(Options(300));
  ASSERT_TRUE(session.ok()) << session.status();
  absl::StatusOr<v1::SessionStarted> started =
      (*session)->WaitStarted(absl::Seconds(20));
  ASSERT_TRUE(started.ok()) << started.status();
  EXPECT_TRUE(started->can_stop());
  ASSERT_TRUE((*session)->SetGoal(Stop(), 90).ok());
  ASSERT_TRUE((*session)->SetGoal(Start(), 210).ok());
  std::vector<v1::SessionEvent> events;
  std::vector<v1::Frame::Locomotion> states;
  v1::Frame frame;
  while (!(*session)->finished()) {
    if ((*session)->NextFrame(&frame, absl::Milliseconds(200)))
      states.push_back(frame.locomotion());
    Collect(**session, &events);
  }
  EXPECT_TRUE((*session)->Await().ok());
  ASSERT_EQ(states.size(), 300u);
  EXPECT_NE(states[89], v1::Frame::LOCOMOTION_STOPPING);
  EXPECT_EQ(states[90], v1::Frame::LOCOMOTION_STOPPING);
  EXPECT_EQ(states[200], v1::Frame::LOCOMOTION_STANDING);
  EXPECT_EQ(states[210], v1::Frame::LOCOMOTION_STARTING);
  EXPECT_NE(states[299], v1::Frame::LOCOMOTION_STANDING);
  uint64_t stopped_at = 0, started_at = 0;
  for (const v1::SessionEvent& e : events) {
    if (e.kind() == v1::SessionEvent::KIND_STOPPED)
      stopped_at = e.frame_index();
    if (e.kind() == v1::SessionEvent::KIND_STARTED)
      started_at = e.frame_index();
  }
  EXPECT_EQ(stopped_at, 125u);  // 1.2 s after frame 90
  EXPECT_GT(started_at, 210u);
  EXPECT_LT(started_at, 240u);
}

TEST_F(SteeringSessionTest, BadGoalsAreRefusedByEventAndTheSessionGoesOn) {
  auto session = client_->OpenSession(Options(400));
  ASSERT_TRUE(session.ok()) << session.status();
  ASSERT_TRUE((*session)->WaitStarted(absl::Seconds(20)).ok());
  const double nan = std::nan("");
  ASSERT_TRUE((*session)->SetGoal(WalkTo(nan, 0, 1)).ok());
  ASSERT_TRUE((*session)->SetGoal(WalkTo(1e7, 0, 1)).ok());
  ASSERT_TRUE((*session)->SetGoal(WalkAlong(0, 1, 0)).ok());  // vertical
  ASSERT_TRUE((*session)->SetGoal(WalkAlong(1, 0, 0), 1000000).ok());
  v1::LocomotionGoal fast_turn = WalkAlong(1, 0, 0);
  fast_turn.set_max_turn_degrees_per_second(1000);
  ASSERT_TRUE((*session)->SetGoal(fast_turn).ok());
  v1::LocomotionGoal stop_along = WalkAlong(1, 0, 0);
  stop_along.set_stop_on_arrival(true);
  ASSERT_TRUE((*session)->SetGoal(stop_along).ok());
  ASSERT_TRUE((*session)->SetGoal(WalkAlong(1, 0, 0)).ok());
  EXPECT_EQ((*session)->SetGoal(v1::LocomotionGoal()).code(),
            absl::StatusCode::kInvalidArgument);
  std::vector<v1::SessionEvent> events;
  v1::Frame frame;
  uint64_t frames = 0;
  while (!(*session)->finished()) {
    if ((*session)->NextFrame(&frame, absl::Milliseconds(200))) ++frames;
    Collect(**session, &events);
  }
  EXPECT_TRUE((*session)->Await().ok());
  EXPECT_EQ(frames, 400u);  // the session went on to its limit
  std::vector<std::string> rejected;
  int accepted = 0;
  for (const v1::SessionEvent& e : events) {
    if (e.kind() == v1::SessionEvent::KIND_GOAL_REJECTED)
      rejected.push_back(e.message());
    if (e.kind() == v1::SessionEvent::KIND_GOAL_ACCEPTED) ++accepted;
  }
  ASSERT_EQ(rejected.size(), 6u);
  EXPECT_THAT(rejected[0], HasSubstr("INVALID_ARGUMENT: goal.goal.walk_to"));
  EXPECT_THAT(rejected[1], HasSubstr("within 10000 m"));
  EXPECT_THAT(rejected[2], HasSubstr("goal.goal.walk_along"));
  EXPECT_THAT(rejected[3], HasSubstr("OUT_OF_RANGE: goal.at_frame"));
  EXPECT_THAT(rejected[4],
              HasSubstr("goal.goal.max_turn_degrees_per_second = 1000"));
  EXPECT_THAT(rejected[5],
              HasSubstr("goal.goal.stop_on_arrival = true; only a walk_to"));
  EXPECT_EQ(accepted, 1);
}

// A bake takes goals by time: walk along +x (native) from 2 s, then to a
// point; the clip ends nearer the point than it started, walking along x
// between; a bad goal is INVALID_ARGUMENT naming goals[i].
TEST_F(SteeringSessionTest, ABakeFollowsItsTimedGoals) {
  BakeOptions options;
  options.model_id = "default_hfcrbm";
  options.schedule = {StyleKeyframe{absl::ZeroDuration(), {{"march", 1.0f}}}};
  options.duration = absl::Seconds(20);
  options.rng_seed = 3;
  options.goals = {{absl::Seconds(2), WalkAlong(1, 0, 0)},
                   {absl::Seconds(10), WalkTo(0, 0, 0)}};
  absl::StatusOr<v1::BakeResponse> baked = client_->Bake(options);
  ASSERT_TRUE(baked.ok()) << baked.status();
  const auto& frames = baked->frames();
  ASSERT_EQ(frames.size(), 600);
  // 6-9 s: walking along +x.
  const v1::Vec3& a = frames[180].root_position();
  const v1::Vec3& b = frames[270].root_position();
  EXPECT_GT(b.x() - a.x(), 0.9 * std::hypot(b.x() - a.x(), b.z() - a.z()));
  // Then back toward the origin: nearer at the end than at 10 s.
  const double at_10 = std::hypot(frames[300].root_position().x(),
                                  frames[300].root_position().z());
  const double at_end = std::hypot(frames[599].root_position().x(),
                                   frames[599].root_position().z());
  EXPECT_LT(at_end, at_10 - 2);
  bool turning = false;
  for (const v1::Frame& f : frames)
    turning = turning || f.locomotion() == v1::Frame::LOCOMOTION_TURNING;
  EXPECT_TRUE(turning);

  options.goals = {{absl::Seconds(1), WalkAlong(0, 0, 0)}};
  baked = client_->Bake(options);
  EXPECT_EQ(baked.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(baked.status().message()),
              HasSubstr("goals[0].goal.walk_along"));
}

TEST_F(SteeringSessionTest, GoalsNeedTheServedCleanup) {
  LiveSession::Options options = Options(30);
  options.raw_motion = true;
  options.goal = WalkTo(1, 0, 1);
  auto session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  const absl::Status status = (*session)->Await();
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition) << status;
  EXPECT_THAT(std::string(status.message()), HasSubstr("open.goal"));

  options.raw_motion = false;
  options.goal = WalkAlong(0, 0, 0);
  session = client_->OpenSession(options);
  ASSERT_TRUE(session.ok()) << session.status();
  const absl::Status bad = (*session)->Await();
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument) << bad;
  EXPECT_THAT(std::string(bad.message()), HasSubstr("open.goal.walk_along"));
}

}  // namespace
}  // namespace stylemotion::client
