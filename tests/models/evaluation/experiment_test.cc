// A reduced experiment on the committed default models: two styles, one seed,
// few Gibbs iterations (the full default is run by the
// models_evaluation_tool_reduced test and docs/EVALUATION.md).
#include "models/evaluation/experiment.h"

#include "gtest/gtest.h"
#include "models/io/model_file.h"
#include "nlohmann/json.hpp"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

std::shared_ptr<const StyleModel> LoadDefault(const std::string& name) {
  auto model = ReadModelFile(stylemotion::testing::SourceDir() +
                             "/models/trained/" + name);
  EXPECT_TRUE(model.ok()) << model.status();
  return model.ok() ? std::make_shared<const StyleModel>(*std::move(model))
                    : nullptr;
}

TEST(RunExperiment, RunsEveryApproachOnTwoStylesOfTheDefaultModels) {
  auto fcrbm = LoadDefault("default_fcrbm.smm");
  auto hfcrbm = LoadDefault("default_hfcrbm.smm");
  ASSERT_NE(fcrbm, nullptr);
  ASSERT_NE(hfcrbm, nullptr);
  auto clips = StyleClipsOfModel(*hfcrbm);
  ASSERT_TRUE(clips.ok()) << clips.status();
  ASSERT_EQ(clips->size(), 8u);

  ExperimentOptions options;
  options.styles = {"march", "quickwalk"};
  options.seeds = 1;
  options.generation.gibbs_iterations = 10;
  int progress_calls = 0;
  options.progress = [&](int done, int total, const std::string&) {
    ++progress_calls;
    EXPECT_LE(done, total);
  };
  auto result = RunExperiment(fcrbm, hfcrbm, testing::DefaultJudge(), options);
  ASSERT_TRUE(result.ok()) << result.status();
  // 5 approaches x 2 ordered blends + 4 model approaches x 2 one-hot runs,
  // and the served copy of each of the 16 model runs.
  EXPECT_EQ(result->runs.size(), 5u * 2 + 4 * 2 + 16);
  EXPECT_EQ(progress_calls, 18);  // served rows judge the same clips
  ASSERT_EQ(result->summaries.size(), 9u);
  for (const ApproachSummary& s : result->summaries) {
    EXPECT_EQ(s.blend_runs, 2);
    EXPECT_EQ(s.grid.rows(), 2);
    EXPECT_EQ(s.seed_success_rates.size(), 1u);
    EXPECT_EQ(s.one_hot_runs, s.approach == Approach::kAnimationBlend ? 0 : 2);
  }
  // The reference row blends real walking: it must pass.
  EXPECT_EQ(result->summaries[4].approach, Approach::kAnimationBlend);
  EXPECT_EQ(result->summaries[4].blend_successes, 2);
  // Served rows follow, in the order of their raw rows: they slide less and
  // go straighter, and the HFCRBM's keep walking (march x quickwalk is the
  // pair whose legs disagree).
  for (int k = 0; k < 4; ++k) {
    const ApproachSummary& raw = result->summaries[k];
    const ApproachSummary& served = result->summaries[5 + k];
    EXPECT_EQ(served.approach, ServedOf(raw.approach));
    EXPECT_TRUE(IsServed(served.approach));
    EXPECT_LT(served.median_foot_skating, raw.median_foot_skating)
        << ApproachTitle(raw.approach);
    EXPECT_LE(served.median_heading_drift, raw.median_heading_drift)
        << ApproachTitle(raw.approach);
    if (UsesHfcrbm(raw.approach)) {
      EXPECT_GE(served.min_net_speed_ratio, 0.8) << ApproachTitle(raw.approach);
    }
  }

  // The JSON parses and holds every summary and every run.
  const nlohmann::json json =
      nlohmann::json::parse(ExperimentToJson(*result, testing::DefaultJudge()));
  ASSERT_EQ(json["approaches"].size(), result->summaries.size());
  for (size_t k = 0; k < result->summaries.size(); ++k) {
    const ApproachSummary& s = result->summaries[k];
    const nlohmann::json& j = json["approaches"][k];
    EXPECT_EQ(j["approach"], ApproachToString(s.approach));
    EXPECT_EQ(j["blend_runs"], s.blend_runs);
    EXPECT_EQ(j["blend_successes"], s.blend_successes);
    EXPECT_EQ(j["grid"].size(), 2u);
    // The diagonal holds the one-hot runs; the reference row has none.
    if (s.one_hot_runs == 0) {
      EXPECT_TRUE(j["grid"][0][0].is_null());
    } else {
      EXPECT_EQ(j["grid"][0][0], s.grid(0, 0));
    }
  }
  EXPECT_EQ(json["approaches"][0]["paper_percent"], 8.3);
  EXPECT_TRUE(json["approaches"][4]["paper_percent"].is_null());
  ASSERT_EQ(json["runs"].size(), result->runs.size());
  EXPECT_EQ(json["runs"][0]["style_probabilities"].size(), 8u);
  EXPECT_EQ(json["styles"], nlohmann::json({"march", "quickwalk"}));
  const std::string markdown =
      ExperimentToMarkdown(*result, testing::DefaultJudge(), "img");
  EXPECT_NE(markdown.find("HFCRBM multi-path"), std::string::npos);
  EXPECT_NE(markdown.find("img/heatmap_animation_blend.png"),
            std::string::npos);
}

TEST(RunExperiment, RejectsBadOptions) {
  ExperimentOptions options;
  options.seeds = 0;
  EXPECT_FALSE(Validate(options).ok());
  options.seeds = 1;
  options.styles = {"march"};
  EXPECT_FALSE(Validate(options).ok());
  options.styles = {};
  options.approaches = {Approach::kHfcrbmMultiPathServed};
  EXPECT_FALSE(Validate(options).ok());  // served rows follow from `served`
  options.approaches = {Approach::kHfcrbmMultiPath};
  options.generation.seed_position = 1.5;
  EXPECT_FALSE(Validate(options).ok());
  options.generation.seed_position = 0;
  options.generation.gibbs_iterations = -1;
  EXPECT_FALSE(Validate(options).ok());
  options.generation.gibbs_iterations = 0;
  options.styles = {"march", "nosuchstyle"};
  auto result =
      RunExperiment(nullptr, nullptr, testing::DefaultJudge(), options);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kNotFound);
}

TEST(BlendClip, GenerationSettingsReachTheGenerator) {
  auto hfcrbm = LoadDefault("default_hfcrbm.smm");
  ASSERT_NE(hfcrbm, nullptr);
  const RealClips& clips = testing::DefaultJudge().clips();
  auto clip = [&](const GenerationSettings& g, uint64_t seed) {
    absl::StatusOr<MatrixD> poses =
        BlendClip(Approach::kHfcrbmMultiPath, clips, nullptr, hfcrbm,
                  /*a=*/0,
                  /*b=*/1,
                  /*weight_a=*/0.5, seed,
                  /*frames=*/20, g);
    EXPECT_TRUE(poses.ok()) << poses.status();
    return poses.ok() ? *poses : MatrixD();
  };
  GenerationSettings sampled;
  sampled.gibbs_iterations = 5;
  // Sampled chains depend on the RNG seed; mean-field chains do not.
  EXPECT_NE(clip(sampled, 1), clip(sampled, 2));
  GenerationSettings mean_field = sampled;
  mean_field.mean_field = true;
  EXPECT_EQ(clip(mean_field, 1), clip(mean_field, 2));
  // A later seed window is other motion.
  GenerationSettings late = mean_field;
  late.seed_position = 1;
  EXPECT_NE(clip(late, 1), clip(mean_field, 1));
}

}  // namespace
}  // namespace stylemotion::evaluation
