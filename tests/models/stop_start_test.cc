// Stopping and starting a served walk: the blend alone (stop_start_blend.h),
// then the default HFCRBM's generator told to stop, stand, start and to walk
// to a point and stand there (locomotion_control.h).
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "gtest/gtest.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/motion/stop_start_blend.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

constexpr int kChannels = 8;

TEST(StopStartBlend, StopsOverItsTimeThenStartsBack) {
  StopStartOptions options;
  options.stop_seconds = 1;
  options.start_seconds = 0.5;
  StopStartBlend blend(10, options);  // 10 fps: 10 frames to stop, 5 to start
  const std::vector<double> standing(kChannels, 2.0);
  std::vector<double> row(kChannels, 1.0);
  blend.Apply(standing.data(), kChannels, row.data());
  EXPECT_EQ(row, std::vector<double>(kChannels, 1.0));  // walking: untouched
  blend.Stop();
  int stopped_on = -1;
  double previous_weight = 0;
  for (int t = 0; t < 12; ++t) {
    std::vector<double> r(kChannels, 1.0);
    blend.Apply(standing.data(), kChannels, r.data());
    EXPECT_GE(blend.standing_weight(), previous_weight);
    previous_weight = blend.standing_weight();
    if (blend.stopped()) stopped_on = t;
    row = r;
  }
  EXPECT_EQ(stopped_on, 9);
  EXPECT_EQ(blend.phase(), GaitPhase::kStanding);
  // Standing: the pose is the standing one, the velocities (2-4) are zero.
  for (int c = 0; c < kChannels; ++c) {
    EXPECT_DOUBLE_EQ(row[c], c >= 2 && c <= 4 ? 0.0 : 2.0) << c;
  }
  blend.Start();
  int started_on = -1;
  for (int t = 0; t < 6; ++t) {
    std::vector<double> r(kChannels, 1.0);
    blend.Apply(standing.data(), kChannels, r.data());
    if (blend.started()) started_on = t;
  }
  EXPECT_EQ(started_on, 4);
  EXPECT_EQ(blend.phase(), GaitPhase::kWalking);
}

TEST(StopStartBlend, AReversalContinuesFromTheBlendInEffect) {
  StopStartBlend blend(30);
  const std::vector<double> standing(kChannels, 0.0);
  std::vector<double> row(kChannels, 1.0);
  blend.Stop();
  for (int t = 0; t < 10; ++t)
    blend.Apply(standing.data(), kChannels, row.data());
  const double weight = blend.standing_weight();
  EXPECT_GT(weight, 0);
  EXPECT_LT(weight, 1);
  blend.Start();
  blend.Apply(standing.data(), kChannels, row.data());
  EXPECT_EQ(blend.phase(), GaitPhase::kStarting);
  EXPECT_LT(blend.standing_weight(), weight);
  EXPECT_GT(blend.standing_weight(), weight - 0.1);  // no pop
}

TEST(StopStartBlend, StopDistanceIsHalfTheStopAtTheWalksSpeed) {
  StopStartOptions options;
  options.stop_seconds = 1.2;
  StopStartBlend blend(30, options);
  // The integral of 1 - smoothstep over the stop is half its time.
  EXPECT_NEAR(blend.StopDistanceSeconds(), 0.6, 0.02);
}

TEST(StopStartBlend, OptionsOutOfRangeAreNamed) {
  StopStartOptions options;
  options.stop_seconds = 0;
  const absl::Status s = Validate(options);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("stop_seconds = 0"), std::string::npos) << s;
}

std::unique_ptr<Generator> ServedGenerator(
    std::shared_ptr<const StyleModel> model) {
  GeneratorOptions options;
  options.style.assign(model->num_styles(), 0.0f);
  options.style[model->FindStyle("sadwalk")] = 1;
  options.seed_clip = "sadwalk";
  options.foot_contact_cleanup = true;
  auto generator = Generator::Create(std::move(model), options);
  EXPECT_TRUE(generator.ok()) << generator.status();
  return generator.ok() ? *std::move(generator) : nullptr;
}

LocomotionGoal GoalOf(LocomotionGoal::Kind kind) {
  LocomotionGoal goal;
  goal.kind = kind;
  return goal;
}

TEST(ServedStopStart, StatesAndMomentsFollowTheCommands) {
  ASSERT_EQ(testing::DefaultHfcrbm()->standing_poses.size(), 8u);
  std::unique_ptr<Generator> generator =
      ServedGenerator(testing::DefaultHfcrbm());
  ASSERT_NE(generator, nullptr);
  GeneratedFrame frame;
  for (int t = 0; t < 90; ++t) generator->Step(&frame);
  ASSERT_TRUE(generator->SetGoal(GoalOf(LocomotionGoal::Kind::kStop)).ok());
  int stopped = 0, started = 0, stopping = 0;
  double x = 0, z = 0;
  for (int t = 0; t < 90; ++t) {
    generator->Step(&frame);
    stopping += frame.locomotion == LocomotionState::kStopping;
    stopped += frame.stopped;
    if (frame.stopped) {
      EXPECT_EQ(frame.locomotion, LocomotionState::kStanding);
      x = frame.pose[0];
      z = frame.pose[2];
    }
  }
  EXPECT_EQ(stopped, 1);
  EXPECT_EQ(stopping, 35);  // 1.2 s at 30 fps, the last frame standing
  EXPECT_EQ(frame.locomotion, LocomotionState::kStanding);
  // Standing still: the root has not moved a centimetre since it stopped.
  EXPECT_LT(std::hypot(frame.pose[0] - x, frame.pose[2] - z), 0.01);
  // A walking goal starts it again.
  LocomotionGoal along = GoalOf(LocomotionGoal::Kind::kWalkAlong);
  along.x = 1;
  ASSERT_TRUE(generator->SetGoal(along).ok());
  generator->Step(&frame);
  EXPECT_EQ(frame.locomotion, LocomotionState::kStarting);
  for (int t = 0; t < 60; ++t) {
    generator->Step(&frame);
    started += frame.started;
  }
  EXPECT_EQ(started, 1);
  EXPECT_NE(frame.locomotion, LocomotionState::kStanding);
}

TEST(ServedStopStart, WalksToAPointAndStandsThere) {
  std::unique_ptr<Generator> generator =
      ServedGenerator(testing::DefaultHfcrbm());
  ASSERT_NE(generator, nullptr);
  GeneratedFrame frame;
  for (int t = 0; t < 30; ++t) generator->Step(&frame);
  LocomotionGoal goal = GoalOf(LocomotionGoal::Kind::kWalkTo);
  goal.x = frame.pose[0] + 3;
  goal.z = frame.pose[2] + 3;
  goal.stop_on_arrival = true;
  ASSERT_TRUE(generator->SetGoal(goal).ok());
  int arrived = 0, arrived_standing = 0;
  for (int t = 0; t < 30 * 20; ++t) {
    generator->Step(&frame);
    arrived += frame.arrived;
    arrived_standing += frame.arrived && frame.stopped;
  }
  EXPECT_EQ(arrived, 1);
  EXPECT_EQ(arrived_standing, 1);  // arrival is the first standing frame
  EXPECT_EQ(frame.locomotion, LocomotionState::kStanding);
  const double off = std::hypot(frame.pose[0] - goal.x, frame.pose[2] - goal.z);
  std::printf("stood %.2f m from the point\n", off);
  EXPECT_LT(off, 0.5);
}

TEST(ServedStopStart, AModelWithoutStandingPosesRefusesStops) {
  auto model = std::make_shared<StyleModel>(*testing::DefaultHfcrbm());
  model->standing_poses.clear();
  std::unique_ptr<Generator> generator = ServedGenerator(model);
  ASSERT_NE(generator, nullptr);
  const absl::Status s =
      generator->SetGoal(GoalOf(LocomotionGoal::Kind::kStop));
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("standing poses"), std::string::npos) << s;
  EXPECT_TRUE(generator->SetGoal(GoalOf(LocomotionGoal::Kind::kFree)).ok());
}

}  // namespace
}  // namespace stylemotion
