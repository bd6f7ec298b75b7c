#include "models/batch_stepper.h"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "models/generator.h"
#include "models/model_file.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

using testing::SmallModel;

std::shared_ptr<const StyleModel> ModelOf(ModelKind kind) {
  static auto fcrbm = SmallModel(ModelKind::kFcrbm);
  static auto hfcrbm = SmallModel(ModelKind::kHfcrbm);
  return kind == ModelKind::kFcrbm ? fcrbm : hfcrbm;
}

// One session of a mixed schedule: steps in ticks [join, leave), with a style
// change (ramped or not) at tick `change_at`.
struct Plan {
  InterpolationMode mode;
  std::vector<float> style;
  int join, leave;
  int change_at;
  std::vector<float> new_style;
  double ramp_seconds;
  int gibbs_iterations = 0;
};

std::vector<Plan> MixedPlans() {
  using M = InterpolationMode;
  return {
      {M::kMultiPath, {0.5f, 0.5f}, 0, 20, 5, {1, 0}, 0.2},
      {M::kStyleLabel, {0.3f, 0.7f}, 0, 14, 8, {0, 1}, 0},
      {M::kMultiPath, {1, 0}, 2, 20, 6, {0.2f, 0.8f}, 0.1},
      {M::kStyleLabel, {1, 0}, 3, 9, -1, {}, 0},
      {M::kMultiPath, {0, 1}, 7, 20, 12, {0.6f, 0.4f}, 0},
      {M::kStyleLabel, {0.5f, 0.5f}, 10, 20, 15, {1, 0}, 0.1},
      {M::kMultiPath, {0.4f, 0.6f}, 1, 17, -1, {}, 0, /*gibbs=*/4},
  };
}

GeneratorOptions OptionsOf(const Plan& plan, uint64_t seed, bool mean_field) {
  GeneratorOptions o;
  o.mode = plan.mode;
  o.style = plan.style;
  o.seed_clip = seed % 2 == 0 ? "march" : "quickwalk";
  o.seed_offset = static_cast<int>(seed % 5);
  o.rng_seed = seed;
  o.mean_field = mean_field;
  o.gibbs_iterations = plan.gibbs_iterations;
  return o;
}

// frames[session][k] is the k-th frame the session generated.
using Frames = std::vector<std::vector<GeneratedFrame>>;

// Runs the plans, batched through one BatchStepper when `batched`, else each
// session alone through Generator::Step.
Frames RunPlans(std::shared_ptr<const StyleModel> model,
                const std::vector<Plan>& plans,
                bool mean_field,
                bool batched,
                int ticks = 20) {
  std::vector<std::unique_ptr<Generator>> generators;
  for (size_t i = 0; i < plans.size(); ++i) {
    auto g = Generator::Create(model, OptionsOf(plans[i], 11 + i, mean_field));
    EXPECT_TRUE(g.ok()) << g.status();
    generators.push_back(*std::move(g));
  }
  BatchStepper stepper(model,
                       static_cast<int>(plans.size()),
                       static_cast<int>(plans.size()) * model->num_styles());
  Frames frames(plans.size());
  for (int t = 0; t < ticks; ++t) {
    std::vector<Generator*> batch;
    std::vector<GeneratedFrame*> out;
    for (size_t i = 0; i < plans.size(); ++i) {
      const Plan& p = plans[i];
      if (t < p.join || t >= p.leave) continue;
      if (t == p.change_at) {
        EXPECT_TRUE(generators[i]->SetStyle(p.new_style, p.ramp_seconds).ok());
      }
      frames[i].emplace_back();
      batch.push_back(generators[i].get());
      out.push_back(&frames[i].back());
    }
    if (batched) {
      stepper.Step(batch, out);
    } else {
      for (size_t k = 0; k < batch.size(); ++k) batch[k]->Step(out[k]);
    }
  }
  return frames;
}

float MaxFeatureDifference(const Frames& a, const Frames& b) {
  float worst = 0;
  EXPECT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].size(), b[i].size());
    for (size_t k = 0; k < a[i].size(); ++k) {
      EXPECT_EQ(a[i][k].index, b[i][k].index);
      EXPECT_EQ(a[i][k].style, b[i][k].style);
      worst = std::max(
          worst, (a[i][k].features - b[i][k].features).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

class BatchStepperKinds : public ::testing::TestWithParam<ModelKind> {};

TEST_P(BatchStepperKinds, MeanFieldBatchesMatchEachSessionAlone) {
  const auto model = ModelOf(GetParam());
  const Frames alone = RunPlans(model, MixedPlans(), true, false);
  const Frames batched = RunPlans(model, MixedPlans(), true, true);
  const float worst = MaxFeatureDifference(alone, batched);
  std::printf("%s: max |batched - alone| over 20 frames = %g\n",
              ModelKindToString(GetParam()),
              worst);
  EXPECT_LE(worst, 1e-5f);
}

TEST_P(BatchStepperKinds, SampledBatchesOfTheSameCompositionAreBitIdentical) {
  const auto model = ModelOf(GetParam());
  const Frames a = RunPlans(model, MixedPlans(), false, true);
  const Frames b = RunPlans(model, MixedPlans(), false, true);
  EXPECT_EQ(MaxFeatureDifference(a, b), 0.0f);
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t k = 0; k < a[i].size(); ++k)
      ASSERT_EQ(a[i][k].pose, b[i][k].pose) << i << " " << k;
  }
}

TEST_P(BatchStepperKinds, ABatchOfOneIsGeneratorStep) {
  const auto model = ModelOf(GetParam());
  std::vector<Plan> plans = MixedPlans();
  plans.resize(1);
  const Frames alone = RunPlans(model, plans, false, false);
  const Frames batched = RunPlans(model, plans, false, true);
  EXPECT_EQ(MaxFeatureDifference(alone, batched), 0.0f);
}

INSTANTIATE_TEST_SUITE_P(BothKinds,
                         BatchStepperKinds,
                         ::testing::Values(ModelKind::kFcrbm,
                                           ModelKind::kHfcrbm),
                         [](const auto& info) {
                           return std::string(ModelKindToString(info.param));
                         });

TEST(BatchStepper, DefaultHfcrbmBatchMatchesEachSessionAlone) {
  absl::StatusOr<StyleModel> read = ReadModelFile(
      testing::SourceDir() + "/models/trained/default_hfcrbm.smm");
  ASSERT_TRUE(read.ok()) << read.status();
  auto model = std::make_shared<const StyleModel>(*std::move(read));
  std::vector<float> two(model->num_styles(), 0.0f), one = two;
  two[0] = two[1] = 0.5f;
  one[1] = 1;
  using M = InterpolationMode;
  // Five sessions, nine rows: GEMM kernels, against GEMVs alone.
  const std::vector<Plan> plans = {
      {M::kMultiPath, two, 0, 3, -1, {}, 0},
      {M::kStyleLabel, two, 0, 3, -1, {}, 0},
      {M::kMultiPath, one, 0, 3, 1, two, 0},
      {M::kMultiPath, two, 0, 3, -1, {}, 0},
      {M::kMultiPath, two, 1, 3, -1, {}, 0},
  };
  const Frames alone = RunPlans(model, plans, true, false, 3);
  const Frames batched = RunPlans(model, plans, true, true, 3);
  const float worst = MaxFeatureDifference(alone, batched);
  std::printf("default hfcrbm: max |batched - alone| over 3 frames = %g\n",
              worst);
  EXPECT_LE(worst, 1e-5f);
}

}  // namespace
}  // namespace stylemotion
