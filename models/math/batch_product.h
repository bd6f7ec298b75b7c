// out = a * b for batch matrices whose row count varies (the training math in
// fcrbm_math.cc, whose weights change every mini-batch; generation multiplies
// by weights packed once, packed_product.h). Eigen's GEMM packs b on every
// call, which dominates for a handful of rows; row-by-row GEMV streams b once
// per row instead. The two kernels round differently, so a row's result depends
// on which side of kMaxRowsForGemv its batch falls: deterministic for a given
// batch size, and equal to the other kernel to float rounding (about 1e-6
// relative).
#ifndef STYLEMOTION_MODELS_MATH_BATCH_PRODUCT_H_
#define STYLEMOTION_MODELS_MATH_BATCH_PRODUCT_H_

#include "models/math/eigen_types.h"

namespace stylemotion {

// Below this many rows, products run as one GEMV per row (measured in
// tests/models/generator_benchmark.cc: 2-path sessions were 3x slower through
// GEMM).
constexpr int kMaxRowsForGemv = 4;

// out = a * b into an already sized destination (a Matrix or a block of the
// first rows of a preallocated batch matrix); never allocates out.
template <typename Lhs, typename Rhs, typename Out>
void MultiplyIntoRows(const Lhs& a, const Rhs& b, Out&& out) {
  if (a.rows() <= kMaxRowsForGemv) {
    for (Eigen::Index r = 0; r < a.rows(); ++r)
      out.row(r).noalias() = a.row(r) * b;
  } else {
    out.noalias() = a * b;
  }
}

template <typename Lhs, typename Rhs>
void MultiplyInto(const Lhs& a, const Rhs& b, Matrix* out) {
  out->resize(a.rows(), b.cols());
  MultiplyIntoRows(a, b, *out);
}

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_BATCH_PRODUCT_H_
