#include "models/math/fcrbm_math.h"

#include "models/math/activation.h"
#include "models/math/batch_product.h"

namespace stylemotion {

void FcrbmStyleGates(const FcrbmWeights& w, const Matrix& labels,
                     Matrix* gates) {
  const Matrix features = labels * w.label_features;
  gates->resize(labels.rows(), w.num_factors());
  gates->noalias() = features * w.feature_factors;
}

void FcrbmPastProjections(const FcrbmWeights& w, const Matrix& past,
                          Matrix* alpha, Matrix* beta) {
  alpha->resize(past.rows(), w.num_factors());
  beta->resize(past.rows(), w.num_factors());
  alpha->noalias() = past * w.past_factors_a;
  beta->noalias() = past * w.past_factors_b;
}

void FcrbmDynamicBiases(const FcrbmWeights& w, const Matrix& alpha,
                        const Matrix& beta, const Matrix& gates,
                        Matrix* visible_bias, Matrix* hidden_bias) {
  visible_bias->resize(alpha.rows(), w.num_visible());
  hidden_bias->resize(beta.rows(), w.num_hidden());
  visible_bias->noalias() =
      alpha.cwiseProduct(gates) * w.visible_factors_a.transpose();
  visible_bias->rowwise() += w.visible_bias.transpose();
  hidden_bias->noalias() =
      beta.cwiseProduct(gates) * w.hidden_factors_b.transpose();
  hidden_bias->rowwise() += w.hidden_bias.transpose();
}

void FcrbmHiddenProbabilities(const FcrbmWeights& w, const Matrix& visible,
                              const Matrix& gates, const Matrix& hidden_bias,
                              Matrix* factor_scratch, Matrix* probabilities) {
  MultiplyInto(visible, w.visible_factors, factor_scratch);
  factor_scratch->array() *= gates.array();
  MultiplyInto(*factor_scratch, w.hidden_factors.transpose(), probabilities);
  *probabilities += hidden_bias;
  SigmoidInPlace(*probabilities);
}

void FcrbmVisibleMean(const FcrbmWeights& w, const Matrix& hidden,
                      const Matrix& gates, const Matrix& visible_bias,
                      Matrix* factor_scratch, Matrix* visible) {
  MultiplyInto(hidden, w.hidden_factors, factor_scratch);
  factor_scratch->array() *= gates.array();
  MultiplyInto(*factor_scratch, w.visible_factors.transpose(), visible);
  *visible += visible_bias;
  if (w.binary_visible) SigmoidInPlace(*visible);
}

double FcrbmEnergy(const FcrbmWeights& w, const RowVector& visible,
                   const RowVector& hidden, const RowVector& past,
                   const RowVector& label) {
  const RowVector gates = (label * w.label_features) * w.feature_factors;
  const RowVector alpha = past * w.past_factors_a;
  const RowVector beta = past * w.past_factors_b;
  const RowVector a_hat =
      w.visible_bias.transpose() +
      alpha.cwiseProduct(gates) * w.visible_factors_a.transpose();
  const RowVector b_hat =
      w.hidden_bias.transpose() +
      beta.cwiseProduct(gates) * w.hidden_factors_b.transpose();
  const RowVector vf = visible * w.visible_factors;
  const RowVector hf = hidden * w.hidden_factors;
  const double interaction = vf.cwiseProduct(hf).cwiseProduct(gates).sum();
  const double visible_term = w.binary_visible
                                  ? -a_hat.dot(visible)
                                  : 0.5 * (visible - a_hat).squaredNorm();
  return visible_term - b_hat.dot(hidden) - interaction;
}

}  // namespace stylemotion
