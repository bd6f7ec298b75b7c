// The weight sweep: blends lean towards the style with the larger weight, and
// bad options are refused.
#include "models/evaluation/weight_sweep.h"

#include <memory>

#include "gtest/gtest.h"
#include "models/model_file.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

TEST(WeightSweep, BlendsLeanTowardsTheHeavierStyle) {
  auto hfcrbm = ReadSharedModelFile(stylemotion::testing::SourceDir() +
                                    "/models/trained/default_hfcrbm.smm");
  ASSERT_TRUE(hfcrbm.ok()) << hfcrbm.status();
  WeightSweepOptions options;
  options.weights = {0.2, 0.8};
  options.styles = {"march", "sadwalk"};
  options.seconds = 4;
  options.generation.gibbs_iterations = 10;
  int progress_calls = 0;
  options.progress = [&](int, int) { ++progress_calls; };
  auto points =
      RunWeightSweep(nullptr, *hfcrbm, testing::DefaultJudge(), options);
  ASSERT_TRUE(points.ok()) << points.status();
  // 2 approaches x 2 weights, 2 ordered pairs each.
  ASSERT_EQ(points->size(), 4u);
  EXPECT_EQ(progress_calls, 8);
  for (const WeightSweepPoint& p : *points) {
    EXPECT_EQ(p.clips, 2);
    EXPECT_NEAR(p.top_a + p.top_b + p.top_other, 1, 1e-9);
    EXPECT_GE(p.mean_p_other, 0);
  }
  // Animation blending of real clips (points 2 and 3): at 0.8 a dominates, at
  // 0.2 b does.
  EXPECT_EQ((*points)[2].approach, Approach::kAnimationBlend);
  EXPECT_GT((*points)[3].mean_p_a, (*points)[3].mean_p_b);
  EXPECT_GT((*points)[2].mean_p_b, (*points)[2].mean_p_a);
  const std::string markdown = WeightSweepToMarkdown(*points);
  EXPECT_NE(markdown.find("| Animation blending"), std::string::npos);
}

TEST(WeightSweep, RejectsBadOptions) {
  WeightSweepOptions options;
  EXPECT_TRUE(Validate(options).ok());
  options.weights = {0.5, 1.0};
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.approaches = {Approach::kHfcrbmMultiPathServed};
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.styles = {"march"};
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.styles = {"march", "nosuchstyle"};
  EXPECT_EQ(RunWeightSweep(nullptr, nullptr, testing::DefaultJudge(), options)
                .status()
                .code(),
            absl::StatusCode::kNotFound);
  options = {};
  options.styles = {"march", "sadwalk"};
  EXPECT_EQ(RunWeightSweep(nullptr, nullptr, testing::DefaultJudge(), options)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);  // no HFCRBM given
}

}  // namespace
}  // namespace stylemotion::evaluation
