// MultiplyPacked against Eigen's product, and the property the batched
// generator relies on: a row's result does not depend on the batch it is in.
#include "models/math/packed_product.h"

#include <cstring>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "models/math/activation.h"

namespace stylemotion {
namespace {

Matrix RandomMatrix(int rows, int cols, unsigned seed) {
  std::srand(seed);
  return Matrix::Random(rows, cols);
}

bool BitEqual(const float* a, const float* b, int n) {
  return std::memcmp(a, b, n * sizeof(float)) == 0;
}

// Shapes of the models' products plus odd ones (columns not a multiple of any
// register width, a single inner term).
const std::vector<std::pair<int, int>> kShapes = {
    {360, 200}, {200, 360}, {62, 600}, {600, 62}, {4320, 200},
    {1, 1},     {3, 17},    {17, 33},  {5, 8},    {9, 47}};

TEST(MultiplyPacked, MatchesEigensProduct) {
  for (const auto& [k, n] : kShapes) {
    const Matrix b = RandomMatrix(k, n, 1);
    const PackedMatrix packed(b);
    EXPECT_EQ(packed.inner_size(), k);
    EXPECT_EQ(packed.cols(), n);
    for (int rows : {1, 2, 5, 12, 13, 30, 64}) {
      const Matrix x = RandomMatrix(rows, k, rows);
      Matrix out(rows, n);
      MultiplyPacked(x, packed, out);
      const Matrix expected = x * b;
      // Sums of k products of magnitude <= 1.
      EXPECT_LE((out - expected).cwiseAbs().maxCoeff(), 2e-6f * k)
          << k << "x" << n << " rows " << rows;
    }
  }
}

TEST(MultiplyPacked, ARowsResultDoesNotDependOnItsBatch) {
  for (const auto& [k, n] : kShapes) {
    const PackedMatrix packed(RandomMatrix(k, n, 2));
    // A batch inside a wider matrix (strides), against each row alone.
    const Matrix wide_x = RandomMatrix(40, k + 3, 3);
    Matrix wide_out = Matrix::Constant(40, n + 5, -7.0f);
    const int rows = 37;
    MultiplyPacked(rows, wide_x.data(), static_cast<int>(wide_x.cols()), packed,
                   wide_out.data(), static_cast<int>(wide_out.cols()));
    Matrix alone(1, n);
    for (int r = 0; r < rows; ++r) {
      MultiplyPacked(1, wide_x.row(r).data(), 0, packed, alone.data(), 0);
      ASSERT_TRUE(BitEqual(alone.data(), wide_out.row(r).data(), n))
          << k << "x" << n << " row " << r;
      // Nothing is written past the n columns of a row.
      for (int c = n; c < wide_out.cols(); ++c)
        ASSERT_EQ(wide_out(r, c), -7.0f);
    }
    for (int r = rows; r < 40; ++r)
      ASSERT_TRUE((wide_out.row(r).array() == -7.0f).all());
  }
}

TEST(MultiplyPacked, EmptyInnerDimensionGivesZeros) {
  const PackedMatrix packed{Matrix(0, 5)};
  Matrix x(3, 0), out = Matrix::Constant(3, 5, 1.0f);
  MultiplyPacked(x, packed, out);
  EXPECT_TRUE((out.array() == 0.0f).all());
}

TEST(SigmoidContiguousInPlace, MatchesTheSigmoidWhereverAnElementSits) {
  const Matrix x = 8.0f * RandomMatrix(1, 1000, 4);
  Matrix reference = x;
  SigmoidInPlace(reference);
  Matrix whole = x;
  SigmoidContiguousInPlace(whole.data(), whole.size());
  EXPECT_LE((whole - reference).cwiseAbs().maxCoeff(), 1e-6f);
  // The same values from every offset and length: bit-identical.
  for (int offset : {1, 3, 7, 16, 600}) {
    Matrix part = x;
    const int n = 1000 - offset - 5;
    SigmoidContiguousInPlace(part.data() + offset, n);
    ASSERT_TRUE(BitEqual(part.data() + offset, whole.data() + offset, n))
        << offset;
  }
}

}  // namespace
}  // namespace stylemotion
