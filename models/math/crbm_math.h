// Batched conditionals of the (reduced) Gaussian-visible CRBM,
// docs/design/models.md section 2. Every matrix has one row per case; outputs
// are resized as needed and written with noalias products.
#ifndef STYLEMOTION_MODELS_MATH_CRBM_MATH_H_
#define STYLEMOTION_MODELS_MATH_CRBM_MATH_H_

#include "models/math/eigen_types.h"
#include "models/math/weights.h"

namespace stylemotion {

// b_hat = b + past * B^T (N x H).
void CrbmHiddenBiasFromPast(const CrbmWeights& w, const Matrix& past,
                            Matrix* hidden_bias);
// a_hat = a + past * A^T (N x D); just a when the model is reduced.
void CrbmVisibleBiasFromPast(const CrbmWeights& w, const Matrix& past,
                             Matrix* visible_bias);
// p(h = 1 | v, past) = sigmoid(v * W^T + b_hat).
void CrbmHiddenProbabilities(const CrbmWeights& w, const Matrix& visible,
                             const Matrix& hidden_bias, Matrix* probabilities);
// E[v | h, past] = h * W + a_hat.
void CrbmVisibleMean(const CrbmWeights& w, const Matrix& hidden,
                     const Matrix& visible_bias, Matrix* visible);
// Energy of one configuration (row vectors), for tests and diagnostics.
double CrbmEnergy(const CrbmWeights& w, const RowVector& visible,
                  const RowVector& hidden, const RowVector& past);

// The filtering distribution p(h_t | v_t, v_<t) at every frame t >= order of a
// sequence (T x D): (T - order) x H. The HFCRBM top layer trains on it.
Matrix CrbmFilteringDistribution(const CrbmWeights& w, const Matrix& sequence);

// The past of frame `frame` of a sequence (its `order` previous rows, newest
// first) into one row of order * D values.
void GatherPast(const Matrix& sequence, int order, int frame, float* out_row);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_CRBM_MATH_H_
