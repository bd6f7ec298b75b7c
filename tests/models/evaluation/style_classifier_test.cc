#include "models/evaluation/style_classifier.h"

#include "gtest/gtest.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

TEST(StyleClassifier, RecognisesHeldOutWalkingOfTheEightStyles) {
  const StyleClassifier& classifier = testing::DefaultJudge().classifier();
  const HeldOutEvaluation& held_out = classifier.held_out();
  ASSERT_EQ(classifier.num_styles(), 8);
  EXPECT_GE(held_out.windows, 8 * 5);
  EXPECT_GE(held_out.accuracy, 0.9);
  for (int s = 0; s < 8; ++s) {
    EXPECT_GT(held_out.confusion.row(s).sum(), 0)
        << classifier.style_names()[s];
  }
}

TEST(StyleClassifier, MeanPosteriorIsADistributionAndIgnoresStanding) {
  const RealClips& clips = testing::DefaultClips();
  const StyleClassifier& classifier = testing::DefaultJudge().classifier();
  const RealClip& clip = clips.clips[2];
  const std::vector<double> p = classifier.MeanPosterior(clip.poses());
  double sum = 0;
  for (double x : p) sum += x;
  EXPECT_NEAR(sum, 1, 1e-9);
  EXPECT_GT(p[2], 0.7);
  // Standing only: no window moves, so no style.
  const MatrixD standing = clip.poses().topRows(clip.walking.begin - 15);
  for (double x : classifier.MeanPosterior(standing)) EXPECT_EQ(x, 0);
}

TEST(StyleClassifier, ClassifiedWindowsCoverTheClipAndAverageToTheMean) {
  const RealClips& clips = testing::DefaultClips();
  const StyleClassifier& classifier = testing::DefaultJudge().classifier();
  const MatrixD& poses = clips.clips[0].poses();
  const std::vector<ClassifiedWindow> windows =
      classifier.ClassifiedWindows(poses);
  ASSERT_FALSE(windows.empty());
  EXPECT_EQ(windows.front().start, 0);
  EXPECT_LE(windows.back().start + classifier.window_frames(), poses.rows());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(classifier.num_styles());
  int moving = 0, standing = 0;
  for (size_t i = 0; i < windows.size(); ++i) {
    if (i > 0) {
      EXPECT_EQ(windows[i].start - windows[i - 1].start,
                classifier.hop_frames());
    }
    EXPECT_NEAR(windows[i].posterior.sum(), 1, 1e-9);
    if (!windows[i].moving) {
      ++standing;
      continue;
    }
    sum += windows[i].posterior;
    ++moving;
  }
  EXPECT_GT(standing, 0);  // the clip starts and ends standing
  ASSERT_GT(moving, 0);
  const std::vector<double> mean = classifier.MeanPosterior(poses);
  for (int s = 0; s < classifier.num_styles(); ++s)
    EXPECT_NEAR(mean[s], sum[s] / moving, 1e-12);
  EXPECT_TRUE(classifier.ClassifiedWindows(poses.topRows(5)).empty());
}

TEST(StyleClassifier, RejectsBadOptions) {
  StyleClassifierOptions options;
  options.held_out_fraction = 1;
  EXPECT_FALSE(StyleClassifier::Train(testing::DefaultClips(), options).ok());
}

}  // namespace
}  // namespace stylemotion::evaluation
