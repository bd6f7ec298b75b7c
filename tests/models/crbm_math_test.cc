#include "models/math/crbm_math.h"

#include <cmath>

#include "gtest/gtest.h"
#include "models/math/activation.h"
#include "models/math/rng.h"

namespace stylemotion {
namespace {

Matrix Random(int rows, int cols, Rng* rng, float scale = 0.5f) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i)
    m.data()[i] = scale * rng->Normal();
  return m;
}

CrbmWeights TinyCrbm(bool reduced, Rng* rng) {
  const int d = 3, h = 4, n = 2;
  CrbmWeights w;
  w.order = n;
  w.visible_hidden = Random(h, d, rng);
  w.past_to_hidden = Random(h, n * d, rng);
  if (!reduced) w.past_to_visible = Random(d, n * d, rng);
  w.visible_bias = Random(d, 1, rng);
  w.hidden_bias = Random(h, 1, rng);
  return w;
}

class CrbmConditionals : public ::testing::TestWithParam<bool> {};

TEST_P(CrbmConditionals, HiddenProbabilitiesMatchBruteForceEnergyDifferences) {
  Rng rng(7);
  const CrbmWeights w = TinyCrbm(GetParam(), &rng);
  const Matrix v = Random(1, 3, &rng, 1.0f), past = Random(1, 6, &rng, 1.0f);
  Matrix bias, probs;
  CrbmHiddenBiasFromPast(w, past, &bias);
  CrbmHiddenProbabilities(w, v, bias, &probs);
  // Every one of the 2^H hidden configurations, flipping each unit in turn.
  for (int config = 0; config < 16; ++config) {
    RowVector h(4);
    for (int j = 0; j < 4; ++j) h[j] = (config >> j) & 1;
    for (int j = 0; j < 4; ++j) {
      RowVector on = h, off = h;
      on[j] = 1;
      off[j] = 0;
      const double e_on = CrbmEnergy(w, v.row(0), on, past.row(0));
      const double e_off = CrbmEnergy(w, v.row(0), off, past.row(0));
      const double expected = 1.0 / (1.0 + std::exp(e_on - e_off));
      EXPECT_NEAR(probs(0, j), expected, 1e-5)
          << "unit " << j << " config " << config;
    }
  }
}

TEST_P(CrbmConditionals, VisibleMeanMinimisesTheGaussianEnergy) {
  Rng rng(8);
  const CrbmWeights w = TinyCrbm(GetParam(), &rng);
  const Matrix h = (Random(1, 4, &rng).array() > 0).cast<float>().matrix();
  const Matrix past = Random(1, 6, &rng, 1.0f);
  Matrix bias, mean;
  CrbmVisibleBiasFromPast(w, past, &bias);
  CrbmVisibleMean(w, h, bias, &mean);
  // For unit-variance Gaussians, E(v) - E(mean) = |v - mean|^2 / 2 for every v.
  const double e_mean = CrbmEnergy(w, mean.row(0), h.row(0), past.row(0));
  for (int trial = 0; trial < 5; ++trial) {
    const Matrix v = Random(1, 3, &rng, 2.0f);
    const double e_v = CrbmEnergy(w, v.row(0), h.row(0), past.row(0));
    EXPECT_NEAR(e_v - e_mean, 0.5 * (v - mean).squaredNorm(), 1e-4);
  }
}

INSTANTIATE_TEST_SUITE_P(ReducedAndFull, CrbmConditionals, ::testing::Bool());

TEST(CrbmFilteringDistribution, HasOneRowPerFrameWithAFullPast) {
  Rng rng(9);
  const CrbmWeights w = TinyCrbm(true, &rng);
  const Matrix sequence = Random(10, 3, &rng);
  const Matrix filtered = CrbmFilteringDistribution(w, sequence);
  ASSERT_EQ(filtered.rows(), 8);
  ASSERT_EQ(filtered.cols(), 4);
  // Row 0 is frame 2 given frames 1 and 0.
  Matrix past(1, 6);
  GatherPast(sequence, 2, 2, past.data());
  EXPECT_FLOAT_EQ(past(0, 0), sequence(1, 0));
  EXPECT_FLOAT_EQ(past(0, 3), sequence(0, 0));
  Matrix bias, probs;
  CrbmHiddenBiasFromPast(w, past, &bias);
  CrbmHiddenProbabilities(w, sequence.row(2), bias, &probs);
  EXPECT_TRUE(probs.isApprox(filtered.row(0)));
}

}  // namespace
}  // namespace stylemotion
