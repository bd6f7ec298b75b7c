#include "models/math/fcrbm_math.h"

#include <cmath>

#include "gtest/gtest.h"
#include "models/math/rng.h"

namespace stylemotion {
namespace {

Matrix Random(int rows, int cols, Rng* rng, float scale = 0.5f) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i)
    m.data()[i] = scale * rng->Normal();
  return m;
}

FcrbmWeights TinyFcrbm(bool binary, Rng* rng) {
  const int d = 3, h = 4, f = 5, fe = 2, l = 3, n = 2;
  FcrbmWeights w;
  w.order = n;
  w.binary_visible = binary;
  w.visible_factors = Random(d, f, rng);
  w.hidden_factors = Random(h, f, rng);
  w.feature_factors = Random(fe, f, rng);
  w.past_factors_a = Random(n * d, f, rng);
  w.visible_factors_a = Random(d, f, rng);
  w.past_factors_b = Random(n * d, f, rng);
  w.hidden_factors_b = Random(h, f, rng);
  w.label_features = Random(l, fe, rng, 1.0f);
  w.visible_bias = Random(d, 1, rng);
  w.hidden_bias = Random(h, 1, rng);
  return w;
}

struct Conditioning {
  Matrix past, label, gates, alpha, beta, visible_bias, hidden_bias;
};

Conditioning Condition(const FcrbmWeights& w, Rng* rng, bool fractional_label) {
  Conditioning c;
  c.past = Random(1, 6, rng, 1.0f);
  c.label = Matrix::Zero(1, 3);
  if (fractional_label) {
    c.label << 0.6f, 0.4f, 0.0f;
  } else {
    c.label(0, 1) = 1;
  }
  FcrbmStyleGates(w, c.label, &c.gates);
  FcrbmPastProjections(w, c.past, &c.alpha, &c.beta);
  FcrbmDynamicBiases(w, c.alpha, c.beta, c.gates, &c.visible_bias,
                     &c.hidden_bias);
  return c;
}

class FcrbmConditionals
    : public ::testing::TestWithParam<std::tuple<bool, bool>> {};

TEST_P(FcrbmConditionals, HiddenProbabilitiesMatchBruteForceEnergyDifferences) {
  const auto [binary, fractional] = GetParam();
  Rng rng(11);
  const FcrbmWeights w = TinyFcrbm(binary, &rng);
  const Conditioning c = Condition(w, &rng, fractional);
  Matrix v = Random(1, 3, &rng, 1.0f);
  if (binary) v = (v.array() > 0).cast<float>().matrix();
  Matrix scratch, probs;
  FcrbmHiddenProbabilities(w, v, c.gates, c.hidden_bias, &scratch, &probs);
  for (int config = 0; config < 16; ++config) {
    RowVector h(4);
    for (int j = 0; j < 4; ++j) h[j] = (config >> j) & 1;
    for (int j = 0; j < 4; ++j) {
      RowVector on = h, off = h;
      on[j] = 1;
      off[j] = 0;
      const double diff =
          FcrbmEnergy(w, v.row(0), on, c.past.row(0), c.label.row(0)) -
          FcrbmEnergy(w, v.row(0), off, c.past.row(0), c.label.row(0));
      EXPECT_NEAR(probs(0, j), 1.0 / (1.0 + std::exp(diff)), 1e-5);
    }
  }
}

TEST_P(FcrbmConditionals, VisibleMeanMatchesBruteForceEnergy) {
  const auto [binary, fractional] = GetParam();
  Rng rng(12);
  const FcrbmWeights w = TinyFcrbm(binary, &rng);
  const Conditioning c = Condition(w, &rng, fractional);
  const Matrix h = (Random(1, 4, &rng).array() > 0).cast<float>().matrix();
  Matrix scratch, mean;
  FcrbmVisibleMean(w, h, c.gates, c.visible_bias, &scratch, &mean);
  if (binary) {
    // p(v_i = 1 | h) from the energy difference of flipping v_i.
    for (int config = 0; config < 8; ++config) {
      RowVector v(3);
      for (int i = 0; i < 3; ++i) v[i] = (config >> i) & 1;
      for (int i = 0; i < 3; ++i) {
        RowVector on = v, off = v;
        on[i] = 1;
        off[i] = 0;
        const double diff =
            FcrbmEnergy(w, on, h.row(0), c.past.row(0), c.label.row(0)) -
            FcrbmEnergy(w, off, h.row(0), c.past.row(0), c.label.row(0));
        EXPECT_NEAR(mean(0, i), 1.0 / (1.0 + std::exp(diff)), 1e-5);
      }
    }
  } else {
    const double e_mean =
        FcrbmEnergy(w, mean.row(0), h.row(0), c.past.row(0), c.label.row(0));
    for (int trial = 0; trial < 5; ++trial) {
      const Matrix v = Random(1, 3, &rng, 2.0f);
      const double e_v =
          FcrbmEnergy(w, v.row(0), h.row(0), c.past.row(0), c.label.row(0));
      EXPECT_NEAR(e_v - e_mean, 0.5 * (v - mean).squaredNorm(), 1e-4);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(GaussianAndBinaryOneHotAndFractional,
                         FcrbmConditionals,
                         ::testing::Combine(::testing::Bool(),
                                            ::testing::Bool()));

TEST(FcrbmStyleGates, AreLinearInTheLabel) {
  Rng rng(13);
  const FcrbmWeights w = TinyFcrbm(false, &rng);
  Matrix labels = Matrix::Identity(3, 3);
  Matrix one_hot;
  FcrbmStyleGates(w, labels, &one_hot);
  Matrix mixed(1, 3);
  mixed << 0.25f, 0.75f, 0.0f;
  Matrix gates;
  FcrbmStyleGates(w, mixed, &gates);
  EXPECT_TRUE(
      gates.isApprox(0.25f * one_hot.row(0) + 0.75f * one_hot.row(1), 1e-5f));
}

}  // namespace
}  // namespace stylemotion
