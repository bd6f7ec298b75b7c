// Batched conditionals of the style-gated FCRBM with shared feature-factor
// weights, docs/design/models.md section 3. Rows are training cases, each may
// carry its own label. Training and the tests use these; generation runs the
// same conditionals on packed weights in batch_stepper.h.
#ifndef STYLEMOTION_MODELS_MATH_FCRBM_MATH_H_
#define STYLEMOTION_MODELS_MATH_FCRBM_MATH_H_

#include "models/math/eigen_types.h"
#include "models/math/weights.h"

namespace stylemotion {

// zeta = (labels * R) * C: N x F style gates.
void FcrbmStyleGates(const FcrbmWeights& w, const Matrix& labels,
                     Matrix* gates);

// alpha = past * PA and beta = past * PB: N x F past projections.
void FcrbmPastProjections(const FcrbmWeights& w, const Matrix& past,
                          Matrix* alpha, Matrix* beta);

// Gated dynamic biases: a_hat = ((alpha . zeta) WA^T) + a (N x D) and
// b_hat = ((beta . zeta) WB^T) + b (N x H).
void FcrbmDynamicBiases(const FcrbmWeights& w, const Matrix& alpha,
                        const Matrix& beta, const Matrix& gates,
                        Matrix* visible_bias, Matrix* hidden_bias);

// p(h = 1 | v) = sigmoid(((v Wv) . zeta) Wh^T + b_hat). `factor_scratch` is N x
// F.
void FcrbmHiddenProbabilities(const FcrbmWeights& w, const Matrix& visible,
                              const Matrix& gates, const Matrix& hidden_bias,
                              Matrix* factor_scratch, Matrix* probabilities);

// E[v | h] = ((h Wh) . zeta) Wv^T + a_hat, passed through a sigmoid for binary
// visibles.
void FcrbmVisibleMean(const FcrbmWeights& w, const Matrix& hidden,
                      const Matrix& gates, const Matrix& visible_bias,
                      Matrix* factor_scratch, Matrix* visible);

// Energy of one configuration (row vectors), for tests: Gaussian visibles have
// sum (v - a_hat)^2 / 2, binary ones -a_hat . v.
double FcrbmEnergy(const FcrbmWeights& w, const RowVector& visible,
                   const RowVector& hidden, const RowVector& past,
                   const RowVector& label);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_FCRBM_MATH_H_
