#include "models/generate/generator.h"

#include <cmath>

#include "gtest/gtest.h"
#include "models/math/interaction_cache.h"
#include "models/model/style_spec.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

using testing::SmallModel;

struct ModeCase {
  ModelKind kind;
  InterpolationMode mode;
};

std::string CaseName(const ::testing::TestParamInfo<ModeCase>& info) {
  return std::string(ModelKindToString(info.param.kind)) +
         InterpolationModeToString(info.param.mode);
}

std::shared_ptr<const StyleModel> ModelOf(ModelKind kind) {
  static auto fcrbm = SmallModel(ModelKind::kFcrbm);
  static auto hfcrbm = SmallModel(ModelKind::kHfcrbm);
  return kind == ModelKind::kFcrbm ? fcrbm : hfcrbm;
}

GeneratorOptions Options(InterpolationMode mode, uint64_t seed = 5) {
  GeneratorOptions o;
  o.mode = mode;
  o.style = {0.5f, 0.5f};
  o.seed_clip = "march";
  o.seed_offset = 3;
  o.rng_seed = seed;
  return o;
}

std::vector<GeneratedFrame> StepFrames(Generator* g, int frames) {
  std::vector<GeneratedFrame> out(frames);
  for (auto& f : out) g->Step(&f);
  return out;
}

class GeneratorModes : public ::testing::TestWithParam<ModeCase> {};

TEST_P(GeneratorModes, SameSeedGivesBitIdenticalFrames) {
  auto a =
      Generator::Create(ModelOf(GetParam().kind), Options(GetParam().mode));
  auto b =
      Generator::Create(ModelOf(GetParam().kind), Options(GetParam().mode));
  ASSERT_TRUE(a.ok() && b.ok()) << a.status();
  const auto fa = StepFrames(a->get(), 40), fb = StepFrames(b->get(), 40);
  for (int t = 0; t < 40; ++t) {
    ASSERT_EQ(fa[t].pose, fb[t].pose) << "frame " << t;
    ASSERT_EQ(fa[t].index, t);
  }
  // Another seed draws other noise. (The tiny HFCRBM's top layer is too weakly
  // coupled after a few epochs for its samples to move the output; the
  // default-model tests cover trained HFCRBMs.)
  if (GetParam().kind == ModelKind::kFcrbm) {
    auto c = Generator::Create(ModelOf(GetParam().kind),
                               Options(GetParam().mode, 6));
    ASSERT_TRUE(c.ok());
    EXPECT_NE(StepFrames(c->get(), 40).back().pose, fa.back().pose);
  }
}

TEST_P(GeneratorModes, ProducesFiniteWalkingPosesThatMoveForward) {
  auto g =
      Generator::Create(ModelOf(GetParam().kind), Options(GetParam().mode));
  ASSERT_TRUE(g.ok()) << g.status();
  const auto frames = StepFrames(g->get(), 90);
  for (const auto& f : frames) {
    ASSERT_EQ(static_cast<int>(f.pose.size()),
              ModelOf(GetParam().kind)->skeleton.pose_size());
    for (double x : f.pose) ASSERT_TRUE(std::isfinite(x));
  }
  // The root is integrated, so the character travels rather than walking in
  // place.
  const double dx = frames.back().pose[0] - frames.front().pose[0];
  const double dz = frames.back().pose[2] - frames.front().pose[2];
  EXPECT_GT(std::hypot(dx, dz), 0.1);
}

TEST_P(GeneratorModes, StyleChangeTakesEffectOnTheNextFrame) {
  auto base =
      Generator::Create(ModelOf(GetParam().kind), Options(GetParam().mode));
  auto changed =
      Generator::Create(ModelOf(GetParam().kind), Options(GetParam().mode));
  ASSERT_TRUE(base.ok() && changed.ok());
  const auto before_a = StepFrames(base->get(), 10),
             before_b = StepFrames(changed->get(), 10);
  ASSERT_EQ(before_a.back().pose, before_b.back().pose);
  ASSERT_TRUE((*changed)->SetStyle({0.0f, 1.0f}).ok());
  GeneratedFrame fa, fb;
  (*base)->Step(&fa);
  (*changed)->Step(&fb);
  EXPECT_EQ(fb.style, (std::vector<float>{0.0f, 1.0f}));
  EXPECT_EQ(fa.style, (std::vector<float>{0.5f, 0.5f}));
  EXPECT_NE(fa.features, fb.features);
}

TEST_P(GeneratorModes, RampMovesTheWeightsInEffectMonotonically) {
  GeneratorOptions o = Options(GetParam().mode);
  o.style = {1.0f, 0.0f};
  auto g = Generator::Create(ModelOf(GetParam().kind), o);
  ASSERT_TRUE(g.ok());
  ASSERT_TRUE((*g)->SetStyle({0.0f, 1.0f}, /*ramp_seconds=*/1.0).ok());
  float previous = 0;
  GeneratedFrame f;
  for (int t = 0; t < 45; ++t) {
    (*g)->Step(&f);
    EXPECT_GE(f.style[1], previous);
    EXPECT_NEAR(f.style[0] + f.style[1], 1.0f, 1e-6);
    previous = f.style[1];
  }
  EXPECT_EQ(f.style[1], 1.0f);  // 30 frames at 30 fps, then the target holds
}

INSTANTIATE_TEST_SUITE_P(
    AllFour, GeneratorModes,
    ::testing::Values(
        ModeCase{ModelKind::kFcrbm, InterpolationMode::kStyleLabel},
        ModeCase{ModelKind::kFcrbm, InterpolationMode::kMultiPath},
        ModeCase{ModelKind::kHfcrbm, InterpolationMode::kStyleLabel},
        ModeCase{ModelKind::kHfcrbm, InterpolationMode::kMultiPath}),
    CaseName);

TEST(Generator, MultiPathWithOneStyleEqualsStyleLabelWithThatStyle) {
  // One path with a one-hot label is exactly the label chain with that label.
  for (ModelKind kind : {ModelKind::kFcrbm, ModelKind::kHfcrbm}) {
    GeneratorOptions a = Options(InterpolationMode::kMultiPath);
    a.style = {0.0f, 1.0f};
    GeneratorOptions b = a;
    b.mode = InterpolationMode::kStyleLabel;
    auto ga = Generator::Create(ModelOf(kind), a);
    auto gb = Generator::Create(ModelOf(kind), b);
    ASSERT_TRUE(ga.ok() && gb.ok());
    EXPECT_EQ(StepFrames(ga->get(), 20).back().pose,
              StepFrames(gb->get(), 20).back().pose);
  }
}

TEST(Generator, MeanFieldAndCallerSuppliedSeedFramesWork) {
  auto model = ModelOf(ModelKind::kHfcrbm);
  GeneratorOptions o = Options(InterpolationMode::kMultiPath);
  o.mean_field = true;
  o.seed_frames = model->seed_clips[1].frames.topRows(model->seed_frames() + 2);
  auto a = Generator::Create(model, o);
  ASSERT_TRUE(a.ok()) << a.status();
  o.rng_seed = 99;  // mean field draws no samples: the seed does not matter
  auto b = Generator::Create(model, o);
  EXPECT_EQ(StepFrames(a->get(), 10).back().pose,
            StepFrames(b->get(), 10).back().pose);
}

TEST(Generator, RejectsBadOptionsWithClearMessages) {
  auto model = ModelOf(ModelKind::kFcrbm);
  GeneratorOptions o = Options(InterpolationMode::kStyleLabel);
  o.style = {0.5f};
  EXPECT_EQ(Generator::Create(model, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  o.style = {0.0f, 0.0f};
  EXPECT_NE(Generator::Create(model, o).status().message().find("all zero"),
            std::string::npos);
  o.style = {-1.0f, 2.0f};
  EXPECT_NE(Generator::Create(model, o).status().message().find("march"),
            std::string::npos);
  o.style = {std::nanf(""), 1.0f};
  EXPECT_FALSE(Generator::Create(model, o).ok());
  o = Options(InterpolationMode::kStyleLabel);
  o.seed_clip = "tango";
  auto unknown = Generator::Create(model, o);
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(unknown.status().message().find("tango"), std::string::npos);
  o = Options(InterpolationMode::kStyleLabel);
  o.seed_offset = 100000;
  EXPECT_EQ(Generator::Create(model, o).status().code(),
            absl::StatusCode::kOutOfRange);
  o = Options(InterpolationMode::kStyleLabel);
  o.seed_frames = Matrix::Zero(2, model->features.num_features());
  EXPECT_NE(Generator::Create(model, o).status().message().find("needs"),
            std::string::npos);
  o.seed_frames = Matrix::Zero(10, 3);
  EXPECT_FALSE(Generator::Create(model, o).ok());

  auto g = Generator::Create(model, Options(InterpolationMode::kStyleLabel));
  ASSERT_TRUE(g.ok());
  EXPECT_FALSE((*g)->SetStyle({1.0f, 0.0f}, -1).ok());
  EXPECT_FALSE(
      (*g)->SetStyle({1.0f, std::numeric_limits<float>::infinity()}).ok());
  EXPECT_EQ((*g)->style_in_effect(),
            (std::vector<float>{0.5f, 0.5f}));  // unchanged
}

TEST(Generator, PathsNextStepCountsTheChainsOfTheNextStep) {
  auto model = ModelOf(ModelKind::kHfcrbm);
  GeneratorOptions o = Options(InterpolationMode::kMultiPath);
  o.style = {1.0f, 0.0f};
  auto g = Generator::Create(model, o);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ((*g)->PathsNextStep(), 1);
  // A ramp to the other style runs both paths until it ends.
  ASSERT_TRUE((*g)->SetStyle({0.0f, 1.0f}, /*ramp_seconds=*/0.1).ok());
  GeneratedFrame frame;
  (*g)->Step(&frame);
  EXPECT_EQ((*g)->PathsNextStep(), 2);
  for (int i = 0; i < 5; ++i) (*g)->Step(&frame);
  EXPECT_EQ((*g)->PathsNextStep(), 1);
  // A style label is one chain whatever the weights.
  auto label =
      Generator::Create(model, Options(InterpolationMode::kStyleLabel));
  ASSERT_TRUE(label.ok());
  EXPECT_EQ((*label)->PathsNextStep(), 1);
}

TEST(StyleSpec, ParsesAndNormalisesNamedWeights) {
  auto model = ModelOf(ModelKind::kFcrbm);
  auto w = ParseStyleSpec(*model, "march=3, quickwalk=1");
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_FLOAT_EQ((*w)[0], 0.75f);
  EXPECT_EQ(FormatStyleVector(*model, *w), "march=0.75,quickwalk=0.25");
  EXPECT_EQ(ParseStyleSpec(*model, "tango=1").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(ParseStyleSpec(*model, "march=1,march=2").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(ParseStyleSpec(*model, "march=abc").ok());
  EXPECT_FALSE(ParseStyleSpec(*model, "march=-1").ok());
  EXPECT_FALSE(ParseStyleSpec(*model, "march=inf").ok());
  EXPECT_FALSE(ParseStyleSpec(*model, "march=0").ok());
  EXPECT_FALSE(ParseStyleSpec(*model, "").ok());
}

}  // namespace
}  // namespace stylemotion

namespace stylemotion {
namespace {

// An FCRBM shaped like the default one (few inputs, many hiddens) so that the
// collapsed interactions pay.
std::shared_ptr<const StyleModel> WideFcrbm(bool with_cache) {
  static std::shared_ptr<StyleModel> base = [] {
    auto model =
        std::make_shared<StyleModel>(*testing::SmallModel(ModelKind::kFcrbm));
    FcrbmTrainingOptions options;
    options.num_hidden = 300;
    options.num_factors = 120;
    options.num_features = 10;
    options.order = 4;
    options.epochs = 2;
    model->fcrbm = *TrainFcrbm(testing::TwoStyleData().sequences, options);
    return model;
  }();
  auto model = std::make_shared<StyleModel>(*base);
  EXPECT_TRUE(CollapsingPays(model->fcrbm));
  model->interaction_cache =
      with_cache ? BuildInteractionCache(model->fcrbm) : nullptr;
  return model;
}

TEST(GeneratorCollapsedInteractions, MatchTheFactoredChainInEveryMode) {
  for (InterpolationMode mode :
       {InterpolationMode::kStyleLabel, InterpolationMode::kMultiPath}) {
    GeneratorOptions o;
    o.mode = mode;
    o.style = {0.3f, 0.7f};
    o.seed_clip = "quickwalk";
    o.mean_field =
        true;  // no sampling, so rounding differences cannot flip a unit
    o.init_noise = 0;
    auto collapsed = Generator::Create(WideFcrbm(true), o);
    auto factored = Generator::Create(WideFcrbm(false), o);
    ASSERT_TRUE(collapsed.ok() && factored.ok());
    GeneratedFrame a, b;
    for (int t = 0; t < 10; ++t) {
      (*collapsed)->Step(&a);
      (*factored)->Step(&b);
      ASSERT_TRUE(a.features.isApprox(b.features, 1e-4f))
          << InterpolationModeToString(mode) << " frame " << t << "\n"
          << (a.features - b.features).cwiseAbs().maxCoeff();
    }
  }
}

TEST(GeneratorCollapsedInteractions, ModelFilesPrepareThemWhenTheyPay) {
  auto wide = WideFcrbm(false);
  StyleModel copy = *wide;
  PrepareForGeneration(&copy);
  ASSERT_NE(copy.interaction_cache, nullptr);
  EXPECT_EQ(copy.interaction_cache->per_style.size(), 2u);
  EXPECT_EQ(copy.interaction_cache->per_style[0].rows(),
            copy.fcrbm.num_visible());
  EXPECT_EQ(copy.interaction_cache->per_style[0].cols(),
            copy.fcrbm.num_hidden());
  StyleModel small = *testing::SmallModel(ModelKind::kHfcrbm);
  PrepareForGeneration(&small);
  EXPECT_EQ(small.interaction_cache,
            nullptr);  // 2 D H > F (D + H): factors are cheaper
}

}  // namespace
}  // namespace stylemotion
