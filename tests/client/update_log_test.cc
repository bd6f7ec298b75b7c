#include "client/update_log.h"

#include <vector>

#include "client/locomotion_goals.h"
#include "gtest/gtest.h"

namespace stylemotion::client {
namespace {

SessionUpdate Style(const StyleWeights& weights, double transition = 0,
                    uint64_t at_frame = 0) {
  return {SessionUpdate::Kind::kStyle, weights, transition, {}, at_frame};
}

SessionUpdate Goal(const v1::LocomotionGoal& goal, uint64_t at_frame = 0) {
  return {SessionUpdate::Kind::kGoal, {}, 0, goal, at_frame};
}

TEST(UpdateLog, ATimedUpdateStillAheadIsSentAgainForItsFrame) {
  UpdateLog log;
  log.Sent(Style({{"sadwalk", 1}}, 0, 300));
  log.StyleApplied(300);
  const std::vector<SessionUpdate> plan = log.PlanResume(120, 30);
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_EQ(plan[0].at_frame, 300u);
  EXPECT_EQ(plan[0].weights, (StyleWeights{{"sadwalk", 1}}));
  EXPECT_TRUE(log.PlanResume(120, 30).empty());  // the plan cleared the log
}

TEST(UpdateLog, WhatIsLeftOfATransitionGoesOn) {
  UpdateLog log;
  log.Sent(Style({{"march", 1}}, 4.0));  // 120 frames from frame 100
  log.StyleApplied(100);
  std::vector<SessionUpdate> plan = log.PlanResume(160, 30);
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_EQ(plan[0].at_frame, 0u);
  EXPECT_NEAR(plan[0].transition_seconds, 2.0, 1e-9);

  log.Sent(Style({{"march", 1}}, 1.0));
  log.StyleApplied(100);
  EXPECT_TRUE(log.PlanResume(160, 30).empty());  // over: the frames carry it
}

TEST(UpdateLog, AnUnansweredUpdateIsSentAgainAsItWas) {
  UpdateLog log;
  log.Sent(Style({{"march", 1}}, 0, 50));   // its frame has passed
  log.Sent(Style({{"march", 1}}, 2.0, 0));  // untimed
  const std::vector<SessionUpdate> plan = log.PlanResume(100, 30);
  ASSERT_EQ(plan.size(), 2u);
  EXPECT_EQ(plan[0].at_frame, 0u);
  EXPECT_EQ(plan[1].at_frame, 0u);
  EXPECT_EQ(plan[1].transition_seconds, 2.0);
}

TEST(UpdateLog, TheGoalInEffectIsSentAgainUntilItIsReached) {
  UpdateLog log;
  log.Sent(Goal(WalkTo(3, 0, 4)));
  log.GoalAccepted(10);
  log.FrameReceived(50, false);
  std::vector<SessionUpdate> plan = log.PlanResume(51, 30);
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_TRUE(plan[0].goal.has_walk_to());

  log.Sent(Goal(WalkTo(3, 0, 4)));
  log.GoalAccepted(10);
  log.FrameReceived(80, /*arrived=*/true);
  EXPECT_TRUE(log.PlanResume(81, 30).empty());  // it walks on, as a new one

  log.Sent(Goal(WalkToAndStop(3, 0, 4)));
  log.GoalAccepted(10);
  log.FrameReceived(80, /*arrived=*/true);
  plan = log.PlanResume(81, 30);
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_TRUE(plan[0].goal.stop());  // it stands there
}

TEST(UpdateLog, ARejectedGoalIsNotSentAgain) {
  UpdateLog log;
  log.Sent(Goal(WalkAlong(1, 0, 0)));
  log.GoalAccepted(5);
  log.Sent(Goal(Stop()));
  log.GoalRejected();
  const std::vector<SessionUpdate> plan = log.PlanResume(40, 30);
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_TRUE(plan[0].goal.has_walk_along());
}

TEST(UpdateLog, PruningKeepsTheUpdatesThatStillMatter) {
  UpdateLog log;
  log.Sent(Style({{"sadwalk", 1}}, 0, 5000));  // far ahead
  log.StyleApplied(5000);
  for (int i = 0; i < 100; ++i) {
    log.Sent(Style({{"march", 1}}, 1.0));
    log.StyleApplied(10 * i);
    log.FrameReceived(10 * i + 1, false);
  }
  const std::vector<SessionUpdate> plan = log.PlanResume(1100, 30);
  ASSERT_EQ(plan.size(), 1u);  // the last transition is over
  EXPECT_EQ(plan[0].at_frame, 5000u);
}

}  // namespace
}  // namespace stylemotion::client
