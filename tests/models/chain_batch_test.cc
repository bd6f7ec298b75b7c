// The generator's chains (ChainBatch over packed weights, collapsed or
// factored) compute the FCRBM conditionals of models/math/fcrbm_math.h, the
// reference training uses: one mean-field step from the same history and style
// gives the same visible means, on both default models and for one-hot and
// mixed labels.
#include "models/generate/chain_batch.h"

#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "models/io/model_file.h"
#include "models/math/fcrbm_math.h"
#include "models/math/rng.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

using StyleTerms = std::vector<std::pair<int, float>>;

// E[v | E[h | start, past], past] by fcrbm_math.h, for the label `terms`.
Matrix ReferenceStep(const FcrbmWeights& w, const Matrix& history, int head,
                     const StyleTerms& terms) {
  const int order = w.order, v = w.num_visible();
  Matrix past(1, order * v), labels = Matrix::Zero(1, w.num_labels());
  for (int k = 0; k < order; ++k)
    past.block(0, k * v, 1, v) = history.row((head - k + order) % order);
  for (const auto& [style, weight] : terms) labels(0, style) = weight;
  Matrix gates, alpha, beta, visible_bias, hidden_bias, scratch, probs, out;
  FcrbmStyleGates(w, labels, &gates);
  FcrbmPastProjections(w, past, &alpha, &beta);
  FcrbmDynamicBiases(w, alpha, beta, gates, &visible_bias, &hidden_bias);
  FcrbmHiddenProbabilities(w, history.row(head), gates, hidden_bias, &scratch,
                           &probs);
  FcrbmVisibleMean(w, probs, gates, visible_bias, &scratch, &out);
  return out;
}

class ChainBatchTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ChainBatchTest, AMeanFieldStepIsTheReferenceConditional) {
  auto model = ReadSharedModelFile(testing::SourceDir() + "/models/trained/" +
                                   GetParam());
  ASSERT_TRUE(model.ok()) << model.status();
  const FcrbmWeights& w = (*model)->fcrbm;
  const int order = w.order, v = w.num_visible();
  // A history of plausible values: in [0, 1] for binary visibles (the
  // HFCRBM's top layer), standard normal for Gaussian ones.
  Rng rng(7);
  Matrix history = Matrix::Zero(order, v);
  rng.AddNormalNoise(history, 1.0f);
  if (w.binary_visible) history = (history.array().tanh() + 1) / 2;
  const int head = 2;

  const std::vector<StyleTerms> labels = {
      {{0, 1.0f}}, {{3, 1.0f}}, {{1, 0.6f}, {5, 0.4f}}};
  ChainBatch chains(*model, /*max_sessions=*/1, /*max_rows=*/1);
  for (const StyleTerms& terms : labels) {
    const Matrix expected = ReferenceStep(w, history, head, terms);
    Matrix label_row = Matrix::Zero(1, w.num_labels()), gates;
    for (const auto& [style, weight] : terms) label_row(0, style) = weight;
    FcrbmStyleGates(w, label_row, &gates);
    const std::vector<StyleTerms> path_terms = {terms};
    const Matrix start = history.row(head);
    Matrix visible;
    ChainSlot slot;
    slot.gibbs_iterations = 1;
    slot.mean_field = true;
    slot.rng = &rng;
    slot.paths = 1;
    slot.gates = &gates;
    slot.path_terms = &path_terms;
    slot.history = &history;
    slot.history_head = head;
    slot.start = &start;
    slot.visible = &visible;
    ChainSlot* slots[] = {&slot};
    chains.Step(slots);
    ASSERT_EQ(visible.rows(), 1);
    ASSERT_EQ(visible.cols(), v);
    const float scale = expected.cwiseAbs().maxCoeff();
    std::printf("%s, %zu style term(s): max difference %.3g of max %.3g\n",
                GetParam().c_str(), terms.size(),
                (visible - expected).cwiseAbs().maxCoeff(), scale);
    EXPECT_LT((visible - expected).cwiseAbs().maxCoeff(), 1e-4f * scale + 1e-5f)
        << GetParam() << " with " << terms.size() << " style term(s)";
  }
}

INSTANTIATE_TEST_SUITE_P(DefaultModels, ChainBatchTest,
                         ::testing::Values("default_fcrbm.smm",
                                           "default_hfcrbm.smm"));

}  // namespace
}  // namespace stylemotion
