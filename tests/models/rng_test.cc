// The fast paths of Rng give exactly the stream of the plain one-draw-at-a-time
// calls, so every seeded result stays bit-identical.
#include "models/math/rng.h"

#include <vector>

#include "gtest/gtest.h"

namespace stylemotion {
namespace {

TEST(RngTest, FillUniformIsTheSameStreamAsUniform) {
  for (int n : {0, 1, 3, 4, 7, 8, 9, 31, 256, 1001}) {
    Rng fast(123), plain(123);
    std::vector<float> out(n + 1, -1.0f);
    fast.FillUniform(out.data(), n);
    for (int i = 0; i < n; ++i)
      ASSERT_EQ(out[i], plain.Uniform()) << n << " " << i;
    EXPECT_EQ(out[n], -1.0f);  // nothing written past n
    // And both continue identically.
    for (int i = 0; i < 10; ++i)
      ASSERT_EQ(fast.NextUint32(), plain.NextUint32());
  }
}

// The reference: one Uniform() per entry in row-major order.
template <typename M>
void ReferenceBernoulli(Rng* rng, M* probs) {
  for (Eigen::Index r = 0; r < probs->rows(); ++r) {
    for (Eigen::Index c = 0; c < probs->cols(); ++c) {
      (*probs)(r, c) = (*probs)(r, c) > rng->Uniform() ? 1.0f : 0.0f;
    }
  }
}

TEST(RngTest, SampleBernoulliMatchesOneDrawPerEntryInRowMajorOrder) {
  Rng init(5);
  Matrix probs(7, 600);  // more columns than one chunk
  for (Eigen::Index r = 0; r < probs.rows(); ++r) {
    for (Eigen::Index c = 0; c < probs.cols(); ++c)
      probs(r, c) = init.Uniform();
  }
  Matrix fast = probs, plain = probs;
  Rng a(9), b(9);
  a.SampleBernoulliInPlace(fast);
  ReferenceBernoulli(&b, &plain);
  EXPECT_EQ(fast, plain);
  // On a block of a bigger matrix too (the batch stepper samples views).
  Matrix big = Matrix::Constant(10, 700, 0.5f);
  Matrix big_plain = big;
  auto block = big.block(2, 3, 5, 650);
  auto block_plain = big_plain.block(2, 3, 5, 650);
  a.SampleBernoulliInPlace(block);
  ReferenceBernoulli(&b, &block_plain);
  EXPECT_EQ(big, big_plain);
  EXPECT_EQ(a.NextUint32(), b.NextUint32());
  // Samples are 0 or 1 with about the right mean.
  const double mean = big.block(2, 3, 5, 650).mean();
  EXPECT_NEAR(mean, 0.5, 0.03);
  EXPECT_EQ(big(0, 0), 0.5f);  // outside the block: untouched
}

}  // namespace
}  // namespace stylemotion
