// Products with a fixed right-hand matrix, packed once (issue 5). A Gibbs
// half-step multiplies a batch of 1-256 rows by one of the model's weight
// matrices, a hundred times a frame. Eigen's GEMM repacks both operands on
// every call and blocks the k-sum by problem size; here the weights are laid
// out once, at model load, in column panels of one SIMD register's width, and a
// register-blocked kernel streams them against broadcast activations.
//
// Two properties the generator relies on:
//   - Speed: about 1.5x Eigen's GEMM at 8-64 rows and 3x its GEMV at 1-2 rows
//     at the models' shapes (tests/models/batch_benchmark.cc, BM_Gemm*).
//   - Row independence: every output element is one fused multiply-add chain
//     over k in order 0..k-1, whatever the row count, the row's position in
//     the batch or the kernel's blocking. A row's result is therefore
//     bit-identical whether it is stepped alone or in any batch.
#ifndef STYLEMOTION_MODELS_MATH_PACKED_PRODUCT_H_
#define STYLEMOTION_MODELS_MATH_PACKED_PRODUCT_H_

#include <cassert>
#include <cstddef>
#include <cstdlib>
#include <memory>
#include <type_traits>

#include "models/math/eigen_types.h"

namespace stylemotion {

// A k x n matrix b laid out for MultiplyPacked: ceil(n / lanes) panels, each
// k rows of `lanes` consecutive columns (zero-padded past n), 64-byte aligned.
class PackedMatrix {
 public:
  PackedMatrix() = default;
  explicit PackedMatrix(const Matrix& b);

  int inner_size() const { return k_; }  // rows of b
  int cols() const { return n_; }
  size_t bytes() const { return size_ * sizeof(float); }

 private:
  struct Free {
    void operator()(float* p) const { std::free(p); }
  };
  friend void MultiplyPacked(int rows, const float* x, int x_stride,
                             const PackedMatrix& b, float* out, int out_stride);

  int k_ = 0, n_ = 0, panels_ = 0;
  size_t size_ = 0;
  std::unique_ptr<float[], Free> data_;
};

// out.row(r) = x.row(r) * b for r < rows; x has b.inner_size() columns and
// rows x_stride floats apart, out has b.cols() columns and rows out_stride
// floats apart. out must not overlap x.
void MultiplyPacked(int rows, const float* x, int x_stride,
                    const PackedMatrix& b, float* out, int out_stride);

// The same for row-major Eigen blocks (a Matrix, its topRows, a row).
template <typename X, typename Out>
void MultiplyPacked(const X& x, const PackedMatrix& b, Out&& out) {
  using OutType = std::decay_t<Out>;
  static_assert(X::IsRowMajor || X::RowsAtCompileTime == 1,
                "MultiplyPacked needs row-major operands");
  static_assert(OutType::IsRowMajor || OutType::RowsAtCompileTime == 1,
                "MultiplyPacked needs row-major operands");
  assert(x.cols() == b.inner_size());
  assert(out.rows() == x.rows() && out.cols() == b.cols());
  assert(x.innerStride() == 1 && out.innerStride() == 1);
  MultiplyPacked(static_cast<int>(x.rows()), x.data(),
                 static_cast<int>(x.outerStride()), b, out.data(),
                 static_cast<int>(out.outerStride()));
}

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_PACKED_PRODUCT_H_
