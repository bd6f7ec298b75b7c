#include "models/math/crbm_math.h"

#include <algorithm>
#include <cassert>

#include "models/math/activation.h"

namespace stylemotion {

void CrbmHiddenBiasFromPast(const CrbmWeights& w, const Matrix& past,
                            Matrix* hidden_bias) {
  hidden_bias->resize(past.rows(), w.num_hidden());
  hidden_bias->noalias() = past * w.past_to_hidden.transpose();
  hidden_bias->rowwise() += w.hidden_bias.transpose();
}

void CrbmVisibleBiasFromPast(const CrbmWeights& w, const Matrix& past,
                             Matrix* visible_bias) {
  visible_bias->resize(past.rows(), w.num_visible());
  if (w.reduced()) {
    visible_bias->rowwise() = w.visible_bias.transpose();
    return;
  }
  visible_bias->noalias() = past * w.past_to_visible.transpose();
  visible_bias->rowwise() += w.visible_bias.transpose();
}

void CrbmHiddenProbabilities(const CrbmWeights& w, const Matrix& visible,
                             const Matrix& hidden_bias, Matrix* probabilities) {
  probabilities->resize(visible.rows(), w.num_hidden());
  probabilities->noalias() = visible * w.visible_hidden.transpose();
  *probabilities += hidden_bias;
  SigmoidInPlace(*probabilities);
}

void CrbmVisibleMean(const CrbmWeights& w, const Matrix& hidden,
                     const Matrix& visible_bias, Matrix* visible) {
  visible->resize(hidden.rows(), w.num_visible());
  visible->noalias() = hidden * w.visible_hidden;
  *visible += visible_bias;
}

double CrbmEnergy(const CrbmWeights& w, const RowVector& visible,
                  const RowVector& hidden, const RowVector& past) {
  RowVector a_hat = w.visible_bias.transpose();
  if (!w.reduced()) a_hat += past * w.past_to_visible.transpose();
  const RowVector b_hat =
      w.hidden_bias.transpose() + past * w.past_to_hidden.transpose();
  const double quadratic = 0.5 * (visible - a_hat).squaredNorm();
  const double hidden_term = b_hat.dot(hidden);
  const double interaction = (hidden * w.visible_hidden).dot(visible);
  return quadratic - hidden_term - interaction;
}

void GatherPast(const Matrix& sequence, int order, int frame, float* out_row) {
  assert(frame >= order && frame < sequence.rows());
  const int dims = static_cast<int>(sequence.cols());
  for (int k = 1; k <= order; ++k) {
    std::copy_n(sequence.row(frame - k).data(), dims, out_row + (k - 1) * dims);
  }
}

Matrix CrbmFilteringDistribution(const CrbmWeights& w, const Matrix& sequence) {
  const int n = w.order;
  const int frames = static_cast<int>(sequence.rows()) - n;
  if (frames <= 0) return Matrix(0, w.num_hidden());
  const int dims = w.num_visible();
  Matrix past(frames, n * dims);
  for (int i = 0; i < frames; ++i)
    GatherPast(sequence, n, n + i, past.row(i).data());
  Matrix hidden_bias;
  CrbmHiddenBiasFromPast(w, past, &hidden_bias);
  Matrix probabilities;
  CrbmHiddenProbabilities(w, sequence.bottomRows(frames), hidden_bias,
                          &probabilities);
  return probabilities;
}

}  // namespace stylemotion
