// The served stage's pose smoothing (models/motion/pose_smoothing.h) on synthetic
// streams: what it keeps, what it removes, and its delay.
#include "models/motion/pose_smoothing.h"

#include <cmath>
#include <vector>

#include "gtest/gtest.h"
#include "models/mocap/skeleton.h"

namespace stylemotion {
namespace {

constexpr int kBones = 3;
constexpr int kPoseSize = 3 + 3 * kBones;
constexpr double kFps = 30;

using PoseRow = std::vector<double>;

// A pose whose bone 1 is rotated `angle` radians about x; the other rotations
// and the root are fixed.
PoseRow PoseWithAngle(double angle) {
  PoseRow row(kPoseSize, 0.0);
  row[1] = 0.9;
  row[3 + 1] = 0.3;       // root rotation about y
  row[3 + 3] = angle;     // bone 1 about x
  row[3 + 6 + 2] = -0.2;  // bone 2 about z
  return row;
}

double AngleOf(const PoseRow& row) { return row[3 + 3]; }

TEST(PoseSmoothingTest, TheFirstFrameAndAStillPosePassUnchanged) {
  PoseSmoother smoother(kPoseSize);
  const PoseRow still = PoseWithAngle(0.4);
  for (int t = 0; t < 20; ++t) {
    PoseRow row = still;
    smoother.Apply(row.data());
    for (int c = 0; c < kPoseSize; ++c) EXPECT_NEAR(row[c], still[c], 1e-12);
  }
}

TEST(PoseSmoothingTest, KeepsAGaitAndShowsItThreeFramesLater) {
  for (double hz : {1.0, 2.0}) {
    PoseSmoother smoother(kPoseSize);
    double worst = 0;
    for (int t = 0; t < 120; ++t) {
      auto angle = [&](int frame) {
        return 0.5 * std::sin(2 * M_PI * hz * frame / kFps);
      };
      PoseRow row = PoseWithAngle(angle(t));
      smoother.Apply(row.data());
      if (t >= kSmoothingTaps) {
        worst = std::max(
            worst, std::abs(AngleOf(row) - angle(t - kSmoothingDelayFrames)));
      }
    }
    // The kernel's gain: 0.9996 at 1 Hz, 0.995 at 2 Hz (of 0.5 rad).
    EXPECT_LT(worst, hz == 1.0 ? 0.001 : 0.004) << hz << " Hz";
  }
}

TEST(PoseSmoothingTest, RemovesFrameToFrameNoise) {
  PoseSmoother smoother(kPoseSize);
  for (int t = 0; t < 40; ++t) {
    const double noise = (t % 2 == 0 ? 1 : -1) * 0.02;
    PoseRow row = PoseWithAngle(0.4 + noise);
    row[0] = 1.0 + noise;  // the root translation too
    smoother.Apply(row.data());
    if (t >= kSmoothingTaps) {
      EXPECT_NEAR(AngleOf(row), 0.4, 0.02 * 0.05) << t;
      EXPECT_NEAR(row[0], 1.0, 1e-12) << t;
    }
  }
}

TEST(PoseSmoothingTest, ARootAtConstantVelocityIsDelayedExactly) {
  PoseSmoother smoother(kPoseSize);
  for (int t = 0; t < 30; ++t) {
    PoseRow row = PoseWithAngle(0.1);
    row[0] = 0.05 * t;
    row[2] = -0.02 * t;
    smoother.Apply(row.data());
    if (t >= kSmoothingTaps) {
      EXPECT_NEAR(row[0], 0.05 * (t - kSmoothingDelayFrames), 1e-12);
      EXPECT_NEAR(row[2], -0.02 * (t - kSmoothingDelayFrames), 1e-12);
    }
  }
}

// An exp-map near pi and its other form (the same rotation): a sign flip of
// the quaternion must not average the rotation away.
TEST(PoseSmoothingTest, EitherFormOfTheSameRotationAverages) {
  PoseSmoother smoother(kPoseSize);
  const double angle = M_PI - 0.01;
  const Vec3 axis = Vec3(1, 2, 0.5).normalized();
  const Vec3 r = angle * axis;
  const Vec3 other = -(2 * M_PI - angle) * axis;
  const Mat3 expected = mocap::ExpMapToRotation(r);
  ASSERT_LT((mocap::ExpMapToRotation(other) - expected).norm(), 1e-9);
  for (int t = 0; t < 20; ++t) {
    PoseRow row = PoseWithAngle(0.1);
    const Vec3& given = t % 2 == 0 ? r : other;
    for (int k = 0; k < 3; ++k) row[3 + 6 + k] = given[k];
    smoother.Apply(row.data());
    const Mat3 got = mocap::ExpMapToRotation(Vec3(row[9], row[10], row[11]));
    EXPECT_LT((got - expected).norm(), 1e-9) << t;
  }
}

TEST(PoseSmoothingTest, ResetStartsTheStreamAfresh) {
  PoseSmoother smoother(kPoseSize);
  for (int t = 0; t < 10; ++t) {
    PoseRow row = PoseWithAngle(0.05 * t);
    smoother.Apply(row.data());
  }
  smoother.Reset();
  PoseRow row = PoseWithAngle(-0.7);
  smoother.Apply(row.data());
  EXPECT_NEAR(AngleOf(row), -0.7, 1e-12);
}

}  // namespace
}  // namespace stylemotion
