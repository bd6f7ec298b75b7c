// The weight sweep: blends lean towards the style with the larger weight, and
// bad options are refused.
#include "models/evaluation/weight_sweep.h"

#include <memory>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "models/io/model_file.h"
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

// The served sweep judges cleaned clips and records every clip's measures.
TEST(WeightSweep, ServedSweepRecordsEveryClip) {
  auto hfcrbm = ReadSharedModelFile(stylemotion::testing::SourceDir() +
                                    "/models/trained/default_hfcrbm.smm");
  ASSERT_TRUE(hfcrbm.ok()) << hfcrbm.status();
  WeightSweepOptions options;
  options.weights = {0.3, 0.5, 0.7};
  options.styles = {"march", "sadwalk"};
  options.seconds = 4;
  options.generation.gibbs_iterations = 10;
  options.served = true;
  std::vector<WeightSweepClip> clips;
  auto points = RunWeightSweep(nullptr, *hfcrbm, testing::DefaultJudge(),
                               options, &clips);
  ASSERT_TRUE(points.ok()) << points.status();
  // 2 approaches x 3 weights x 2 ordered pairs.
  ASSERT_EQ(clips.size(), 12u);
  for (const WeightSweepClip& c : clips) EXPECT_GT(c.net_speed, 0);
  const std::string table = StyleControllerToMarkdown(clips);
  EXPECT_NE(table.find("| Animation blending (time-warped linear) | 1 |"),
            std::string::npos)
      << table;
}

// The controller summary counts a pair whose positions fall as a's weight
// rises as in order, and a cue that goes up then down as not monotone.
TEST(StyleController, CountsOrderAndMonotoneFigures) {
  std::vector<WeightSweepClip> clips;
  const double weights[] = {0.3, 0.5, 0.7};
  for (int k = 0; k < 3; ++k) {
    WeightSweepClip in_order{Approach::kHfcrbmMultiPath,
                             weights[k],
                             0,
                             1,
                             0.8 - 0.3 * k,
                             1.0 + 0.1 * k};
    in_order.cues[kAnkleLift] = k == 1 ? 0.1 : 0.3;  // dips: not monotone
    clips.push_back(in_order);
    WeightSweepClip reversed{
        Approach::kHfcrbmMultiPath, weights[k], 0, 2, 0.2 + 0.3 * k, 1.0};
    clips.push_back(reversed);
  }
  const std::string table = StyleControllerToMarkdown(clips);
  // 2 pairs: 1 in order; net speed monotone in both (one constant); ankle
  // lift monotone in 1.
  EXPECT_NE(table.find("| HFCRBM multi-path (hidden layer) | 2 | 50% | 100% |"),
            std::string::npos)
      << table;
  EXPECT_EQ(StyleControllerToMarkdown({}), "");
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
