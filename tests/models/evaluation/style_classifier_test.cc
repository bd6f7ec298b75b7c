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

TEST(StyleClassifier, RejectsBadOptions) {
  StyleClassifierOptions options;
  options.held_out_fraction = 1;
  EXPECT_FALSE(StyleClassifier::Train(testing::DefaultClips(), options).ok());
}

}  // namespace
}  // namespace stylemotion::evaluation
