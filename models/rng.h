// A small, fast, seedable random number generator (PCG32). Bit-identical across
// runs and compilers for the same seed, unlike std::normal_distribution, whose
// algorithm is left to the library.
#ifndef STYLEMOTION_MODELS_RNG_H_
#define STYLEMOTION_MODELS_RNG_H_

#include <cmath>
#include <cstdint>

#include "models/eigen_types.h"

namespace stylemotion {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0x853c49e6748fea9bULL) { Seed(seed); }

  void Seed(uint64_t seed) {
    state_ = 0;
    has_spare_normal_ = false;
    NextUint32();
    state_ += seed;
    NextUint32();
  }

  uint32_t NextUint32() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + kIncrement;
    const uint32_t xorshifted =
        static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }

  // Uniform in [0, 1) with 24 random bits, exactly representable as float.
  float Uniform() {
    return static_cast<float>(NextUint32() >> 8) * (1.0f / 16777216.0f);
  }

  // Standard normal by the Box-Muller transform (pairs cached).
  float Normal() {
    if (has_spare_normal_) {
      has_spare_normal_ = false;
      return spare_normal_;
    }
    float u1 = Uniform();
    while (u1 <= 0.0f) u1 = Uniform();
    const float u2 = Uniform();
    const float radius = std::sqrt(-2.0f * std::log(u1));
    const float angle = 6.2831853071795864f * u2;
    spare_normal_ = radius * std::sin(angle);
    has_spare_normal_ = true;
    return radius * std::cos(angle);
  }

  // Replaces every entry p of `probs` by a Bernoulli(p) sample, 0 or 1.
  template <typename Derived>
  void SampleBernoulliInPlace(Eigen::DenseBase<Derived>& probs) {
    for (Eigen::Index r = 0; r < probs.rows(); ++r) {
      for (Eigen::Index c = 0; c < probs.cols(); ++c) {
        probs(r, c) = probs(r, c) > Uniform() ? 1.0f : 0.0f;
      }
    }
  }

  // Adds stddev * N(0, 1) to every entry.
  template <typename Derived>
  void AddNormalNoise(Eigen::DenseBase<Derived>& values, float stddev) {
    for (Eigen::Index r = 0; r < values.rows(); ++r) {
      for (Eigen::Index c = 0; c < values.cols(); ++c)
        values(r, c) += stddev * Normal();
    }
  }

 private:
  static constexpr uint64_t kIncrement = 1442695040888963407ULL;
  uint64_t state_ = 0;
  bool has_spare_normal_ = false;
  float spare_normal_ = 0.0f;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_RNG_H_
