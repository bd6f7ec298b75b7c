// Elementwise activations shared by every model.
#ifndef STYLEMOTION_MODELS_MATH_ACTIVATION_H_
#define STYLEMOTION_MODELS_MATH_ACTIVATION_H_

#include <cstddef>

#include "models/math/eigen_types.h"

namespace stylemotion {

// x <- 1 / (1 + exp(-x)), vectorised by Eigen.
template <typename Derived>
void SigmoidInPlace(Eigen::MatrixBase<Derived>& x) {
  x = (1.0f + (-x.array()).exp()).inverse().matrix();
}

// The same over n contiguous floats, in fixed chunks of 16 through Eigen's
// packet code (the tail via a zero-padded chunk), so every element gets the
// same instructions wherever it sits. The generator needs that: on an unaligned
// block Eigen peels the head with scalar code, whose exp rounds differently,
// which would make a row's result depend on its position in a batch.
void SigmoidContiguousInPlace(float* data, size_t n);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_ACTIVATION_H_
