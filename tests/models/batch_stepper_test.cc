#include "models/generate/batch_stepper.h"

#include <cstdio>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "gtest/gtest.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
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
                const std::vector<Plan>& plans, bool mean_field, bool batched,
                int ticks = 20) {
  std::vector<std::unique_ptr<Generator>> generators;
  for (size_t i = 0; i < plans.size(); ++i) {
    auto g = Generator::Create(model, OptionsOf(plans[i], 11 + i, mean_field));
    EXPECT_TRUE(g.ok()) << g.status();
    generators.push_back(*std::move(g));
  }
  BatchStepper stepper(model, static_cast<int>(plans.size()),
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

// Exact equality of everything a frame carries.
void ExpectIdentical(const Frames& a, const Frames& b) {
  EXPECT_EQ(MaxFeatureDifference(a, b), 0.0f);
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    for (size_t k = 0; k < a[i].size() && k < b[i].size(); ++k)
      ASSERT_EQ(a[i][k].pose, b[i][k].pose)
          << "session " << i << " frame " << k;
  }
}

class BatchStepperKinds
    : public ::testing::TestWithParam<std::tuple<ModelKind, bool>> {};

TEST_P(BatchStepperKinds, BatchesAreBitIdenticalToEachSessionAlone) {
  const auto [kind, mean_field] = GetParam();
  const auto model = ModelOf(kind);
  const Frames alone = RunPlans(model, MixedPlans(), mean_field, false);
  const Frames batched = RunPlans(model, MixedPlans(), mean_field, true);
  ExpectIdentical(alone, batched);
}

INSTANTIATE_TEST_SUITE_P(
    KindsAndSampling, BatchStepperKinds,
    ::testing::Combine(::testing::Values(ModelKind::kFcrbm, ModelKind::kHfcrbm),
                       ::testing::Bool()),
    [](const auto& info) {
      return std::string(ModelKindToString(std::get<0>(info.param))) +
             (std::get<1>(info.param) ? "_mean_field" : "_sampled");
    });

std::shared_ptr<const StyleModel> DefaultModel(const std::string& file) {
  absl::StatusOr<StyleModel> read =
      ReadModelFile(testing::SourceDir() + "/models/trained/" + file);
  EXPECT_TRUE(read.ok()) << read.status();
  return std::make_shared<const StyleModel>(*std::move(read));
}

TEST(BatchStepper, DefaultHfcrbmBatchIsBitIdenticalToEachSessionAlone) {
  const auto model = DefaultModel("default_hfcrbm.smm");
  std::vector<float> two(model->num_styles(), 0.0f), one = two;
  two[0] = two[1] = 0.5f;
  one[1] = 1;
  using M = InterpolationMode;
  // Five sessions, nine rows (more than one register block of rows), sampled.
  const std::vector<Plan> plans = {
      {M::kMultiPath, two, 0, 3, -1, {}, 0},
      {M::kStyleLabel, two, 0, 3, -1, {}, 0},
      {M::kMultiPath, one, 0, 3, 1, two, 0},
      {M::kMultiPath, two, 0, 3, -1, {}, 0},
      {M::kMultiPath, two, 1, 3, -1, {}, 0},
  };
  ExpectIdentical(RunPlans(model, plans, false, false, 3),
                  RunPlans(model, plans, false, true, 3));
}

TEST(BatchStepper, DefaultFcrbmMixesCollapsedAndFactoredRowsExactly) {
  // The default FCRBM runs collapsed (D = 62 is small); a label blend of four
  // styles does not pay collapsed and runs factored, in the same batch.
  const auto model = DefaultModel("default_fcrbm.smm");
  ASSERT_NE(model->interaction_cache, nullptr);
  const int styles = model->num_styles();
  std::vector<float> four(styles, 0.0f), two = four, one = four;
  four[0] = four[1] = four[2] = four[3] = 0.25f;
  two[2] = two[5] = 0.5f;
  one[4] = 1;
  using M = InterpolationMode;
  const std::vector<Plan> plans = {
      {M::kStyleLabel, four, 0, 3, -1, {}, 0},
      {M::kMultiPath, two, 0, 3, -1, {}, 0},
      {M::kStyleLabel, two, 0, 3, 1, one, 0},
      {M::kMultiPath, four, 0, 3, -1, {}, 0},
      {M::kStyleLabel, one, 1, 3, 2, four, 0},
  };
  ExpectIdentical(RunPlans(model, plans, false, false, 3),
                  RunPlans(model, plans, false, true, 3));
}

}  // namespace
}  // namespace stylemotion
