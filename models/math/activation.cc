#include "models/math/activation.h"

#include <algorithm>

namespace stylemotion {

void SigmoidContiguousInPlace(float* data, size_t n) {
  constexpr size_t kChunk = 16;
  using Chunk = Eigen::Array<float, kChunk, 1>;
  size_t i = 0;
  for (; i + kChunk <= n; i += kChunk) {
    Eigen::Map<Chunk, Eigen::Unaligned> x(data + i);
    x = (1.0f + (-x).exp()).inverse();
  }
  if (i < n) {
    Chunk x = Chunk::Zero();
    std::copy(data + i, data + n, x.data());
    x = (1.0f + (-x).exp()).inverse();
    std::copy(x.data(), x.data() + (n - i), data + i);
  }
}

}  // namespace stylemotion
