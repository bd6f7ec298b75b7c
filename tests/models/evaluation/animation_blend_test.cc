#include "models/evaluation/animation_blend.h"

#include "gtest/gtest.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

TEST(GaitCycles, FindsCyclesOfAPlausibleLengthInEveryClip) {
  const RealClips& clips = testing::DefaultClips();
  for (const RealClip& clip : clips.clips) {
    const std::vector<GaitCycle> cycles =
        GaitCycles(clips.skeleton, clip, clips.fps);
    EXPECT_GE(cycles.size(), 3u) << clip.style;
    for (const GaitCycle& c : cycles) {
      EXPECT_GE(c.end - c.begin, 0.5 * clips.fps);
      EXPECT_LE(c.end - c.begin, 2.5 * clips.fps);
    }
  }
}

TEST(TimeWarpedBlend, OfAClipWithItselfIsAWalkOfThatStyle) {
  const RealClips& clips = testing::DefaultClips();
  const Judge& judge = testing::DefaultJudge();
  AnimationBlendOptions options;
  auto poses = TimeWarpedBlend(clips.skeleton, clips.clips[0], clips.clips[0],
                               clips.fps, options);
  ASSERT_TRUE(poses.ok()) << poses.status();
  ASSERT_EQ(poses->rows(), options.frames);
  const Verdict v = judge.Evaluate(*poses, 0, 0);
  EXPECT_TRUE(v.success()) << v.FailureSummary();
}

TEST(TimeWarpedBlend, OfTwoStylesIsFiniteAndTakesThePaceBetweenThem) {
  const RealClips& clips = testing::DefaultClips();
  const Judge& judge = testing::DefaultJudge();
  auto poses = TimeWarpedBlend(clips.skeleton, clips.clips[0], clips.clips[1],
                               clips.fps, {});
  ASSERT_TRUE(poses.ok()) << poses.status();
  ASSERT_TRUE(poses->allFinite());
  const ClipMeasurement m = judge.Measure(*poses);
  const double pa = judge.reference(0).gait_period,
               pb = judge.reference(1).gait_period;
  EXPECT_GT(m.motion.gait_period, 0.9 * std::min(pa, pb));
  EXPECT_LT(m.motion.gait_period, 1.1 * std::max(pa, pb));
}

TEST(TimeWarpedBlend, RejectsBadOptions) {
  const RealClips& clips = testing::DefaultClips();
  AnimationBlendOptions options;
  options.weight_a = 2;
  EXPECT_FALSE(TimeWarpedBlend(clips.skeleton, clips.clips[0], clips.clips[1],
                               clips.fps, options)
                   .ok());
}

}  // namespace
}  // namespace stylemotion::evaluation
