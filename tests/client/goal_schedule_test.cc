// Timed stops and starts as the CLI reads them (goal_schedule.h) and a
// course's trailing "stop" (waypoint_course.h), without a server. The CLI
// tests run both against a real one.
#include "client/goal_schedule.h"

#include <string>
#include <vector>

#include "client/waypoint_course.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace stylemotion::client {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(TakeGoalKeys, MovesStopsAndStartsOutAndLeavesTheStyleKeys) {
  std::vector<std::string> tokens = {"--style",   "march=1", "--at",
                                     "2s",        "stop",    "--at=2.5s",
                                     "sadwalk=1", "--at=5s", "start"};
  absl::StatusOr<std::vector<GoalKeyframe>> keys = TakeGoalKeys(&tokens);
  ASSERT_TRUE(keys.ok()) << keys.status();
  ASSERT_EQ(keys->size(), 2u);
  EXPECT_EQ((*keys)[0].at, absl::Seconds(2));
  EXPECT_TRUE((*keys)[0].goal.stop());
  EXPECT_EQ((*keys)[1].at, absl::Seconds(5));
  EXPECT_TRUE((*keys)[1].goal.start());
  EXPECT_THAT(tokens,
              ElementsAre("--style", "march=1", "--at=2.5s", "sadwalk=1"));
}

TEST(TakeGoalKeys, RefusesKeysOutOfOrderAndBadTimes) {
  std::vector<std::string> tokens = {"--at", "3s", "stop",
                                     "--at", "2s", "start"};
  EXPECT_THAT(
      std::string(TakeGoalKeys(&tokens).status().message()),
      HasSubstr("--at 2s start is not after the previous stop or start"));
  tokens = {"--at", "soon", "stop"};
  EXPECT_THAT(std::string(TakeGoalKeys(&tokens).status().message()),
              HasSubstr("--at soon stop"));
}

TEST(ScheduledGoalSender, SendsEachKeyALeadAheadTimedToItsFrame) {
  const std::vector<GoalKeyframe> keys = {{absl::Seconds(2), "stop", {}},
                                          {absl::Seconds(5), "start", {}}};
  ScheduledGoalSender sender(keys, 30, absl::Seconds(1));
  std::vector<uint64_t> sent;
  const auto send = [&sent](const v1::LocomotionGoal&, uint64_t at_frame) {
    sent.push_back(at_frame);
    return absl::OkStatus();
  };
  for (int frame = 0; frame < 200; ++frame) {
    ASSERT_TRUE(sender.OnFrame(frame / 30.0, send).ok());
    if (frame == 29) {
      EXPECT_TRUE(sent.empty());  // 1 s: 2 s - lead, not yet
    }
  }
  EXPECT_THAT(sent, ElementsAre(60u, 150u));
}

TEST(WaypointCourse, ATrailingStopStandsAtTheLastPoint) {
  absl::StatusOr<WaypointCourse> course =
      WaypointCourse::Parse("0,3;2,5;stop", v1::COORDINATE_SYSTEM_NATIVE);
  ASSERT_TRUE(course.ok()) << course.status();
  EXPECT_EQ(course->size(), 2u);
  EXPECT_FALSE(course->First().stop_on_arrival());
  v1::Frame arrived;
  arrived.set_goal_arrived(true);
  const std::optional<v1::LocomotionGoal> last = course->OnFrame(arrived);
  ASSERT_TRUE(last.has_value());
  EXPECT_TRUE(last->stop_on_arrival());
  EXPECT_FLOAT_EQ(last->walk_to().x(), 2);
  EXPECT_THAT(std::string(WaypointCourse::Parse("stop;0,3",
                                                v1::COORDINATE_SYSTEM_NATIVE)
                              .status()
                              .message()),
              HasSubstr("'stop' ends a course"));
}

}  // namespace
}  // namespace stylemotion::client
