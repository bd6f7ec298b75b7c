// Elementwise activations shared by every model.
#ifndef STYLEMOTION_MODELS_ACTIVATION_H_
#define STYLEMOTION_MODELS_ACTIVATION_H_

#include "models/eigen_types.h"

namespace stylemotion {

// x <- 1 / (1 + exp(-x)), vectorised by Eigen.
template <typename Derived>
void SigmoidInPlace(Eigen::MatrixBase<Derived>& x) {
  x = (1.0f + (-x.array()).exp()).inverse().matrix();
}

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_ACTIVATION_H_
