// A small, fast, seedable random number generator (PCG32). Bit-identical across
// runs and compilers for the same seed, unlike std::normal_distribution, whose
// algorithm is left to the library.
#ifndef STYLEMOTION_MODELS_MATH_RNG_H_
#define STYLEMOTION_MODELS_MATH_RNG_H_

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "models/math/eigen_types.h"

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
    state_ = old * kMultiplier + kIncrement;
    return Output(old);
  }

  // Uniform in [0, 1) with 24 random bits, exactly representable as float.
  float Uniform() { return ToUniform(NextUint32()); }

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

  // Writes the next n Uniform() values: exactly what n calls return, and the
  // state ends where they leave it. PCG32's state is one serial chain of
  // 64-bit multiply-adds; four lanes started at states t, t+1, t+2, t+3 and
  // each advanced four steps at a time (jump-ahead by a multiplier of A^4)
  // produce the same stream with four independent chains, which overlap in
  // the pipeline.
  void FillUniform(float* out, int n) {
    int i = 0;
    if (n >= 8) {
      uint64_t s0 = state_;
      uint64_t s1 = s0 * kMultiplier + kIncrement;
      uint64_t s2 = s1 * kMultiplier + kIncrement;
      uint64_t s3 = s2 * kMultiplier + kIncrement;
      for (; i + 4 <= n; i += 4) {
        out[i] = ToUniform(Output(s0));
        out[i + 1] = ToUniform(Output(s1));
        out[i + 2] = ToUniform(Output(s2));
        out[i + 3] = ToUniform(Output(s3));
        s0 = s0 * kMultiplier4 + kIncrement4;
        s1 = s1 * kMultiplier4 + kIncrement4;
        s2 = s2 * kMultiplier4 + kIncrement4;
        s3 = s3 * kMultiplier4 + kIncrement4;
      }
      state_ = s0;  // advanced by i steps
    }
    for (; i < n; ++i) out[i] = Uniform();
  }

  // Replaces every entry p of `probs` by a Bernoulli(p) sample, 0 or 1, with
  // the draws taken in row-major order. Branch-free: the compare against a
  // random number would mispredict about half the time.
  template <typename Derived>
  void SampleBernoulliInPlace(Eigen::DenseBase<Derived>& probs) {
    constexpr int kChunk = 256;
    float u[kChunk];
    for (Eigen::Index r = 0; r < probs.rows(); ++r) {
      for (Eigen::Index c0 = 0; c0 < probs.cols(); c0 += kChunk) {
        const int n =
            static_cast<int>(std::min<Eigen::Index>(kChunk, probs.cols() - c0));
        FillUniform(u, n);
        for (int k = 0; k < n; ++k) {
          probs(r, c0 + k) = static_cast<float>(probs(r, c0 + k) > u[k]);
        }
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
  static constexpr uint64_t kMultiplier = 6364136223846793005ULL;
  static constexpr uint64_t kIncrement = 1442695040888963407ULL;
  // Four steps at once: s -> A^4 s + (A^3 + A^2 + A + 1) c (mod 2^64).
  static constexpr uint64_t kMultiplier4 =
      kMultiplier * kMultiplier * kMultiplier * kMultiplier;
  static constexpr uint64_t kIncrement4 =
      kIncrement * (kMultiplier * kMultiplier * kMultiplier +
                    kMultiplier * kMultiplier + kMultiplier + 1);

  // PCG32's output permutation (XSH RR) of a state.
  static uint32_t Output(uint64_t state) {
    const uint32_t xorshifted =
        static_cast<uint32_t>(((state >> 18u) ^ state) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(state >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  static float ToUniform(uint32_t bits) {
    return static_cast<float>(bits >> 8) * (1.0f / 16777216.0f);
  }

  uint64_t state_ = 0;
  bool has_spare_normal_ = false;
  float spare_normal_ = 0.0f;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_RNG_H_
