// Steering through the client library against the real stylemotion-server
// binary: a course walked goal by goal (in Unity coordinates, so the server's
// conversion is part of it) with a style change mid-turn, the events a goal
// gets, and bad goals refused by event while the session goes on.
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
  LiveSession::Options options = Options(3000);
  options.goal = WalkTo(course[0].first, 0, course[0].second);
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
        ASSERT_TRUE(
            (*session)
                ->SetGoal(WalkTo(course[next].first, 0, course[next].second))
                .ok());
      }
    }
  }
  Collect(**session, &events);
  (*session)->Cancel();
  EXPECT_EQ(arrivals, course.size());
  // Each arrival was told as an event too, naming its frame.
  int arrived_events = 0, accepted_events = 0;
  for (const v1::SessionEvent& e : events) {
    if (e.kind() == v1::SessionEvent::KIND_GOAL_ARRIVED) ++arrived_events;
    if (e.kind() == v1::SessionEvent::KIND_GOAL_ACCEPTED) ++accepted_events;
  }
  EXPECT_EQ(arrived_events, static_cast<int>(course.size()));
  EXPECT_EQ(accepted_events, static_cast<int>(course.size()));
  EXPECT_TRUE(style_changed);
  EXPECT_TRUE(saw_turning);
  for (double d : arrival_distances) EXPECT_LE(d, 0.25 + 1e-3);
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
  ASSERT_EQ(rejected.size(), 5u);
  EXPECT_THAT(rejected[0], HasSubstr("INVALID_ARGUMENT: goal.goal.walk_to"));
  EXPECT_THAT(rejected[1], HasSubstr("within 10000 m"));
  EXPECT_THAT(rejected[2], HasSubstr("goal.goal.walk_along"));
  EXPECT_THAT(rejected[3], HasSubstr("OUT_OF_RANGE: goal.at_frame"));
  EXPECT_THAT(rejected[4],
              HasSubstr("goal.goal.max_turn_degrees_per_second = 1000"));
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
