#include "models/evaluation/motion_measures.h"

#include <cmath>

#include "gtest/gtest.h"
#include "models/mocap/amc.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Median, TakesTheMiddleOrTheMeanOfTheMiddleTwo) {
  EXPECT_EQ(Median({}), 0);
  EXPECT_EQ(Median({3, 1, 2}), 2);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
}

TEST(JointDofAngles, RebuildEveryBoneRotationOfARealClip) {
  const RealClips& clips = testing::DefaultClips();
  const mocap::Skeleton& skeleton = clips.skeleton;
  const MatrixD& poses = clips.clips[0].poses();
  const MatrixD angles = JointDofAngles(skeleton, poses);
  ASSERT_EQ(angles.cols(), static_cast<int>(JointDofNames(skeleton).size()));
  for (int t = 0; t < poses.rows(); t += 7) {
    int column = 0;
    for (int b = 1; b < skeleton.num_bones(); ++b) {
      Mat3 rebuilt = Mat3::Identity();
      for (mocap::DofKind kind : skeleton.bones[b].dofs) {
        rebuilt = mocap::AxisRotation(kind, angles(t, column++)) * rebuilt;
      }
      const double* r = poses.row(t).data() + 3 + 3 * b;
      const Mat3 expected = mocap::ExpMapToRotation(Vec3(r[0], r[1], r[2]));
      EXPECT_LT((rebuilt - expected).norm(), 1e-9)
          << skeleton.bones[b].name << " frame " << t;
    }
  }
}

TEST(JointDofAngles, AreTheAmcValues) {
  const RealClips& clips = testing::DefaultClips();
  const mocap::Skeleton& skeleton = clips.skeleton;
  auto motion =
      mocap::ReadAmc(stylemotion::testing::DataDir() + "/105_19.amc", skeleton);
  ASSERT_TRUE(motion.ok()) << motion.status();
  const MatrixD angles =
      JointDofAngles(skeleton, mocap::AmcToPoses(skeleton, *motion));
  const std::vector<std::string> names = JointDofNames(skeleton);
  for (int d = 0; d < angles.cols(); ++d) {
    for (int t = 0; t < angles.rows(); t += 11) {
      // Equal up to whole turns (the thumbs pass +-180 degrees).
      const double turns =
          std::round((angles(t, d) - motion->values(t, 6 + d)) / 360);
      EXPECT_NEAR(angles(t, d) - 360 * turns, motion->values(t, 6 + d), 1e-6)
          << names[d];
    }
  }
}

TEST(MeanSquaredJointJerk, IsZeroForConstantAngularVelocity) {
  const mocap::Skeleton& skeleton = testing::DefaultClips().skeleton;
  MatrixD poses = MatrixD::Zero(60, skeleton.pose_size());
  const int knee = skeleton.FindBone("ltibia");
  for (int t = 0; t < poses.rows(); ++t) poses(t, 3 + 3 * knee) = 0.01 * t;
  EXPECT_NEAR(MeanSquaredJointJerk(skeleton, poses, 30, {knee}), 0, 1e-12);
  poses(30, 3 + 3 * knee) += 0.01;
  EXPECT_GT(MeanSquaredJointJerk(skeleton, poses, 30, {knee}), 1);
}

TEST(FootSkating, MeasuresOnlyPointsNearTheGround) {
  std::vector<std::array<Vec3, 6>> feet(31);
  for (int t = 0; t < 31; ++t) {
    for (int i = 0; i < 6; ++i)
      feet[t][i] = Vec3(0, 0.5, 0);       // in the air, moving
    feet[t][0] = Vec3(0.01 * t, 0.0, 0);  // on the ground, 0.3 m/s
    feet[t][1] = Vec3(0.1 * t, 0.5, 0);
  }
  EXPECT_NEAR(FootSkating(feet, 30, {0, 0, 0, 0, 0, 0}), 0.3, 1e-9);
}

TEST(HeadingDrift, IsTheTurningRate) {
  MatrixD poses = MatrixD::Zero(300, 6);
  for (int t = 0; t < 300; ++t) {
    // 10 deg/s about the vertical axis.
    const double angle = 10.0 * kPi / 180 * t / 30.0;
    poses(t, 4) = angle;
  }
  EXPECT_NEAR(HeadingDrift(poses, 30), 10, 1e-6);
}

TEST(MeasureMotion, FlagsNonFiniteClips) {
  const RealClips& clips = testing::DefaultClips();
  MatrixD poses = clips.clips[0].poses().topRows(60);
  poses(10, 20) = std::nan("");
  EXPECT_FALSE(MeasureMotion(clips.skeleton, poses, clips.fps, {}).finite);
}

}  // namespace
}  // namespace stylemotion::evaluation
