#include "models/motion/pose_smoothing.h"

#include "models/mocap/skeleton.h"

namespace stylemotion {
namespace {

// Weights of the half-band kernel by a frame's age (0: the newest).
constexpr std::array<double, kSmoothingTaps> kWeights = {
    -1 / 32.0, 0, 9 / 32.0, 16 / 32.0, 9 / 32.0, 0, -1 / 32.0};

}  // namespace

PoseSmoother::PoseSmoother(int pose_size) : rotations_((pose_size - 3) / 3) {}

void PoseSmoother::Push(const double* pose_row) {
  const Vec3 translation(pose_row[0], pose_row[1], pose_row[2]);
  if (!started_) {
    translations_.fill(translation);
  } else {
    newest_ = (newest_ + 1) % kSmoothingTaps;
    translations_[newest_] = translation;
  }
  for (size_t b = 0; b < rotations_.size(); ++b) {
    const double* r = pose_row + 3 + 3 * b;
    const Quat q(mocap::ExpMapToRotation(Vec3(r[0], r[1], r[2])));
    if (!started_) {
      rotations_[b].fill(q);
    } else {
      rotations_[b][newest_] = q;
    }
  }
  started_ = true;
}

void PoseSmoother::Apply(double* pose_row) {
  Push(pose_row);
  Vec3 smoothed = Vec3::Zero();
  for (int age = 0; age < kSmoothingTaps; ++age)
    smoothed += kWeights[age] * translations_[Slot(age)];
  for (int c = 0; c < 3; ++c) pose_row[c] = smoothed[c];

  const int middle =
      (newest_ - kSmoothingDelayFrames + kSmoothingTaps) % kSmoothingTaps;
  for (size_t b = 0; b < rotations_.size(); ++b) {
    const Quat& reference = rotations_[b][middle];
    Eigen::Vector4d sum = Eigen::Vector4d::Zero();
    for (int age = 0; age < kSmoothingTaps; ++age) {
      const Quat& q = rotations_[b][Slot(age)];
      const double w = kWeights[age];
      sum += (q.dot(reference) < 0 ? -w : w) * q.coeffs();
    }
    Quat mean;
    mean.coeffs() = sum.normalized();
    const Vec3 r = mocap::RotationToExpMap(mean.toRotationMatrix());
    double* out = pose_row + 3 + 3 * b;
    for (int c = 0; c < 3; ++c) out[c] = r[c];
  }
}

}  // namespace stylemotion
