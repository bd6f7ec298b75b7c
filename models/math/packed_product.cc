#include "models/math/packed_product.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <utility>

namespace stylemotion {
namespace {

// One panel is one SIMD register of columns; the kernel keeps kRowBlock x 2
// registers of accumulators (24 of AVX-512's 32, 12 of AVX's 16) and loads
// two panel registers per k, broadcasting one activation per row.
#if defined(__AVX512F__)
constexpr int kLanes = 16;
constexpr int kRowBlock = 12;
#elif defined(__AVX__)
constexpr int kLanes = 8;
constexpr int kRowBlock = 6;
#else
constexpr int kLanes = 4;
constexpr int kRowBlock = 6;
#endif
constexpr size_t kAlignment = 64;

// GCC vector extensions: the compiler maps them to the widest registers the
// target has, and `acc += b * a` with a scalar a to a broadcast FMA.
typedef float Lanes __attribute__((vector_size(kLanes * sizeof(float))));
typedef float UnalignedLanes
    __attribute__((vector_size(kLanes * sizeof(float)), aligned(4)));

// Computes columns [panel * kLanes, ...) of kRows rows for kPanels panels.
template <int kRows, int kPanels>
inline void PanelKernel(const float* x, int x_stride, const float* panels,
                        int k, int valid_in_last, float* out, int out_stride) {
  Lanes acc[kRows][kPanels];
  for (int i = 0; i < kRows; ++i)
    for (int j = 0; j < kPanels; ++j) acc[i][j] = Lanes{};
  const size_t panel_size = static_cast<size_t>(k) * kLanes;
  for (int kk = 0; kk < k; ++kk) {
    Lanes b[kPanels];
    for (int j = 0; j < kPanels; ++j)
      b[j] = *reinterpret_cast<const Lanes*>(panels + j * panel_size +
                                             kk * kLanes);
    for (int i = 0; i < kRows; ++i) {
      const float a = x[static_cast<size_t>(i) * x_stride + kk];
      for (int j = 0; j < kPanels; ++j) acc[i][j] += b[j] * a;
    }
  }
  for (int i = 0; i < kRows; ++i) {
    float* row = out + static_cast<size_t>(i) * out_stride;
    for (int j = 0; j < kPanels; ++j) {
      if (j == kPanels - 1 && valid_in_last < kLanes) {
        for (int l = 0; l < valid_in_last; ++l)
          row[j * kLanes + l] = acc[i][j][l];
      } else {
        *reinterpret_cast<UnalignedLanes*>(row + j * kLanes) = acc[i][j];
      }
    }
  }
}

struct Shape {
  int k, n, panels;
  const float* data;
};

// All columns of kRows rows, two panels at a time.
template <int kRows>
void RowBlock(const float* x, int x_stride, const Shape& b, float* out,
              int out_stride) {
  const size_t panel_size = static_cast<size_t>(b.k) * kLanes;
  const int valid_in_last = b.n - (b.panels - 1) * kLanes;
  int p = 0;
  for (; p + 2 <= b.panels; p += 2) {
    PanelKernel<kRows, 2>(x, x_stride, b.data + p * panel_size, b.k,
                          p + 2 == b.panels ? valid_in_last : kLanes,
                          out + p * kLanes, out_stride);
  }
  if (p < b.panels) {
    PanelKernel<kRows, 1>(x, x_stride, b.data + p * panel_size, b.k,
                          valid_in_last, out + p * kLanes, out_stride);
  }
}

using RowBlockFn = void (*)(const float*, int, const Shape&, float*, int);

template <int... kRows>
constexpr std::array<RowBlockFn, sizeof...(kRows)> MakeRowBlocks(
    std::integer_sequence<int, kRows...>) {
  return {&RowBlock<kRows + 1>...};
}

// kRowBlocks[r - 1] handles r rows.
constexpr auto kRowBlocks =
    MakeRowBlocks(std::make_integer_sequence<int, kRowBlock>{});

}  // namespace

PackedMatrix::PackedMatrix(const Matrix& b)
    : k_(static_cast<int>(b.rows())),
      n_(static_cast<int>(b.cols())),
      panels_((n_ + kLanes - 1) / kLanes) {
  size_ = static_cast<size_t>(panels_) * k_ * kLanes;
  const size_t bytes =
      (std::max<size_t>(size_, 1) * sizeof(float) + kAlignment - 1) /
      kAlignment * kAlignment;
  data_.reset(static_cast<float*>(std::aligned_alloc(kAlignment, bytes)));
  for (int p = 0; p < panels_; ++p) {
    float* panel = data_.get() + static_cast<size_t>(p) * k_ * kLanes;
    for (int kk = 0; kk < k_; ++kk) {
      for (int l = 0; l < kLanes; ++l) {
        const int col = p * kLanes + l;
        panel[kk * kLanes + l] = col < n_ ? b(kk, col) : 0.0f;
      }
    }
  }
}

void MultiplyPacked(int rows, const float* x, int x_stride,
                    const PackedMatrix& b, float* out, int out_stride) {
  if (rows <= 0 || b.n_ == 0) return;
  if (b.k_ == 0) {
    for (int r = 0; r < rows; ++r)
      std::fill_n(out + static_cast<size_t>(r) * out_stride, b.n_, 0.0f);
    return;
  }
  const Shape shape{b.k_, b.n_, b.panels_, b.data_.get()};
  // Balanced row blocks (64 rows: 11, 11, 11, 11, 10, 10 rather than five
  // of 12 and a slow block of 4); the blocking never changes a row's result.
  const int blocks = (rows + kRowBlock - 1) / kRowBlock;
  const int base = rows / blocks, larger = rows % blocks;
  int r = 0;
  for (int block = 0; block < blocks; ++block) {
    const int count = base + (block < larger ? 1 : 0);
    kRowBlocks[count - 1](x + static_cast<size_t>(r) * x_stride, x_stride,
                          shape, out + static_cast<size_t>(r) * out_stride,
                          out_stride);
    r += count;
  }
}

}  // namespace stylemotion
