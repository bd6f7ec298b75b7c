// Steering on the default HFCRBM, served (multi-path, foot-contact cleanup): a
// walk reaches every point of a course, and holds a commanded heading. The
// figures printed here are the ones docs/EVALUATION.md ("Steering") quotes.
#include "models/motion/steering.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "models/evaluation/steering_course.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/mocap/skeleton.h"
#include "models/motion/preprocessing.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Unit tests of the controller alone.
TEST(Steering, TurnsTowardAPointAtTheBoundedRate) {
  SteeringOptions options;
  options.max_turn_degrees_per_second = 30;
  Steering steering(30, options);
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkTo;
  goal.x = -10;  // behind a walker travelling along +z ... far to the side
  goal.z = 0;
  steering.SetGoal(goal);
  steering.Observe(0, 0, 0);
  // Travel = heading + pi/2 before any measurement: heading 0 walks along +z.
  const double next = steering.NextHeading(0);
  EXPECT_NEAR(std::abs(next), 1.0 * kPi / 180, 1e-9);  // 30 deg/s at 30 fps
  EXPECT_EQ(steering.state(), LocomotionState::kTurning);
}

TEST(Steering, AGoalMayAskForItsOwnTurnRate) {
  Steering steering(30);  // 60 deg/s by default
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkAlong;
  goal.x = -1;  // a half turn from travelling along +z... well over a step
  goal.z = -1;
  goal.max_turn_degrees_per_second = 90;
  steering.SetGoal(goal);
  steering.Observe(0, 0, 0);
  EXPECT_NEAR(std::abs(steering.NextHeading(0)), 3.0 * kPi / 180, 1e-9);
  goal.max_turn_degrees_per_second = 0;
  steering.SetGoal(goal);
  EXPECT_NEAR(std::abs(steering.NextHeading(0)), 2.0 * kPi / 180, 1e-9);
}

TEST(Steering, TheStylesTurnRateReplacesTheDefault) {
  Steering steering(30);
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkAlong;
  goal.x = -1;
  goal.z = -1;
  steering.SetGoal(goal);
  steering.Observe(0, 0, 0);
  steering.SetStyleTurnRate(72);
  EXPECT_NEAR(std::abs(steering.NextHeading(0)), 2.4 * kPi / 180, 1e-9);
}

TEST(Steering, NoGoalHoldsTheHeading) {
  Steering steering(30);
  steering.Observe(1, 2, 0.7);
  EXPECT_EQ(steering.NextHeading(0.7), 0.7);
  EXPECT_EQ(steering.state(), LocomotionState::kWalking);
  EXPECT_FALSE(steering.arrived());
}

TEST(Steering, ArrivesOnceWithinTheRadiusThenWalksOn) {
  Steering steering(30);
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkTo;
  goal.x = 1;
  goal.z = 0;
  steering.SetGoal(goal);
  steering.Observe(0.5, 0, 0);
  EXPECT_FALSE(steering.arrived());
  steering.Observe(0.8, 0, 0);
  EXPECT_TRUE(steering.arrived());
  EXPECT_EQ(steering.goal().kind, LocomotionGoal::Kind::kFree);
  steering.NextHeading(0);
  EXPECT_FALSE(steering.arrived());
}

// Every style and four 50/50 blends: each point reached within 0.25 m (the
// arrival radius, as served), and no circling (the path at most 1.5x the
// straight legs between the points).
TEST(SteeringOnTheDefaultModel, ReachesEveryPointOfACourse) {
  const std::vector<std::string> styles = {"march=1",
                                           "quickwalk=1",
                                           "slowwalk=1",
                                           "sadwalk=1",
                                           "sexywalk=1",
                                           "machowalk=1",
                                           "shywalk=1",
                                           "normalwalk=1",
                                           "march=0.5,quickwalk=0.5",
                                           "sadwalk=0.5,machowalk=0.5",
                                           "slowwalk=0.5,sexywalk=0.5",
                                           "shywalk=0.5,normalwalk=0.5"};
  for (const std::string& style : styles) {
    absl::StatusOr<CourseRun> run = WalkCourse(testing::DefaultHfcrbm(), style);
    ASSERT_TRUE(run.ok()) << run.status();
    std::string closest;
    for (double d : run->closest) closest += " " + std::to_string(d);
    std::printf(
        "course %-28s %5.1f s reached %d path/straight %.2f closest:%s\n",
        style.c_str(), run->seconds, run->points_reached, run->path_ratio,
        closest.c_str());
    EXPECT_EQ(run->points_reached, 5) << style;
    for (double d : run->closest) EXPECT_LE(d, 0.25) << style;
    EXPECT_LT(run->path_ratio, 1.5) << style;
  }
}

// Each style turns at its own pace, its clip's (the model file's
// turn_degrees_per_second): machowalk 72 deg/s, shywalk 60, a 50/50 blend of
// the two 66. Read off the frames: a half turn is TURNING until the held
// heading is within 5 degrees of the new one, about 175 / rate seconds (the
// turn's size differs a little with the sway of the frame it starts on), so
// the times go inversely as the rates.
TEST(SteeringOnTheDefaultModel, TurnsAtTheStylesOwnPace) {
  const std::shared_ptr<const StyleModel> model = testing::DefaultHfcrbm();
  ASSERT_EQ(model->turn_degrees_per_second.size(), 8u);
  std::vector<double> seconds;
  for (const auto& [style, rate] : std::vector<std::pair<std::string, double>>{
           {"machowalk=1", 72},
           {"shywalk=1", 60},
           {"machowalk=0.5,shywalk=0.5", 66}}) {
    auto generator = ServedGenerator(model, style, 3);
    ASSERT_TRUE(generator.ok()) << generator.status();
    GeneratedFrame frame;
    for (int t = 0; t < 60; ++t) (*generator)->Step(&frame);
    // Back the way it came (travel = heading + pi/2, reversed).
    const double heading = RootHeading(mocap::ExpMapToRotation(
        Vec3(frame.pose[3], frame.pose[4], frame.pose[5])));
    LocomotionGoal back;
    back.kind = LocomotionGoal::Kind::kWalkAlong;
    back.x = std::sin(heading);
    back.z = -std::cos(heading);
    ASSERT_TRUE((*generator)->SetGoal(back).ok());
    int turning = 0;
    for (int t = 0; t < 150; ++t) {
      (*generator)->Step(&frame);
      turning += frame.locomotion == LocomotionState::kTurning;
    }
    seconds.push_back(turning / 30.0);
    std::printf("%-26s turned for %.2f s (its pace %.0f deg/s)\n",
                style.c_str(), seconds.back(), rate);
    EXPECT_NEAR(175 / seconds.back(), rate, 6) << style;
  }
  EXPECT_GT(seconds[1], seconds[2]);
  EXPECT_GT(seconds[2], seconds[0]);
  EXPECT_NEAR(seconds[1] / seconds[0], 72.0 / 60, 0.06);
}

// A commanded direction is walked: within 5 degrees (median) of it, and
// drifting under 1 deg/s over 30 s.
TEST(SteeringOnTheDefaultModel, HoldsACommandedHeading) {
  for (const std::string style :
       {"march=1", "sadwalk=1", "march=0.5,quickwalk=0.5"}) {
    absl::StatusOr<HeadingRun> run =
        HoldHeading(testing::DefaultHfcrbm(), style);
    ASSERT_TRUE(run.ok()) << run.status();
    std::printf("heading %-24s median error %.1f deg, drift %.2f deg/s\n",
                style.c_str(), run->median_error_degrees,
                run->drift_degrees_per_second);
    EXPECT_LE(run->median_error_degrees, 5) << style;
    EXPECT_LE(run->drift_degrees_per_second, 1) << style;
  }
}

}  // namespace
}  // namespace stylemotion
