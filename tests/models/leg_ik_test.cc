// Two-bone leg IK on the real subject 105 skeleton: reachable targets are hit
// exactly by changing only the thigh and the knee, the knee stays a one-dof
// hinge within its limits, and unreachable targets get the nearest reach.
#include "models/motion/leg_ik.h"

#include <cmath>
#include <vector>

#include "gtest/gtest.h"
#include "models/mocap/amc.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct LegFixture {
  mocap::Skeleton skeleton;
  std::vector<double> pose;  // a mid-stride frame of March
  LegChain leg;
  int hip_bone = -1;  // the thigh's parent
};

const LegFixture& Fixture() {
  static const LegFixture* fixture = [] {
    auto* f = new LegFixture;
    auto skeleton = mocap::ReadAsf(testing::DataDir() + "/105.asf");
    EXPECT_TRUE(skeleton.ok()) << skeleton.status();
    if (!skeleton.ok()) return f;
    f->skeleton = *skeleton;
    auto motion =
        mocap::ReadAmc(testing::DataDir() + "/105_19.amc", f->skeleton);
    EXPECT_TRUE(motion.ok()) << motion.status();
    if (!motion.ok()) return f;
    const MatrixD poses = mocap::AmcToPoses(f->skeleton, *motion);
    f->pose.assign(poses.row(600).data(), poses.row(600).data() + poses.cols());
    auto leg = FindLegChain(f->skeleton, f->skeleton.FindBone("ltibia"));
    EXPECT_TRUE(leg.ok()) << leg.status();
    if (leg.ok()) f->leg = *leg;
    f->hip_bone = f->skeleton.bones[f->leg.thigh].parent;
    return f;
  }();
  return *fixture;
}

// World rotation of a bone, by forward kinematics.
Mat3 WorldRotation(const mocap::Skeleton& skeleton, int bone,
                   const double* pose) {
  if (bone == 0) return mocap::LocalRotation(skeleton, 0, pose);
  return WorldRotation(skeleton, skeleton.bones[bone].parent, pose) *
         mocap::LocalRotation(skeleton, bone, pose);
}

Vec3 Ankle(const LegFixture& f, const std::vector<double>& pose) {
  return mocap::JointWorldPositions(f.skeleton, pose.data())[f.leg.shin];
}

Vec3 Reach(const LegFixture& f, const Vec3& target, std::vector<double>* pose) {
  const std::vector<Vec3> joints =
      mocap::JointWorldPositions(f.skeleton, pose->data());
  return ReachWithLeg(f.skeleton, f.leg,
                      WorldRotation(f.skeleton, f.hip_bone, pose->data()),
                      joints[f.hip_bone], target, pose->data());
}

// The knee's angle (degrees) about its one dof axis, and whether its rotation
// is about that axis only.
double KneeDegrees(const LegFixture& f, const std::vector<double>& pose) {
  const int s = f.leg.shin;
  const Vec3 r(pose[3 + 3 * s], pose[4 + 3 * s], pose[5 + 3 * s]);
  EXPECT_NEAR(r.y(), 0, 1e-9);
  EXPECT_NEAR(r.z(), 0, 1e-9);
  return r.x() * 180 / kPi;
}

TEST(LegIkTest, FindsTheKneeAndRefusesJointsThatAreNotHinges) {
  const LegFixture& f = Fixture();
  EXPECT_EQ(f.skeleton.bones[f.leg.thigh].name, "lfemur");
  EXPECT_EQ(f.skeleton.bones[f.leg.shin].name, "ltibia");
  EXPECT_EQ(
      FindLegChain(f.skeleton, f.skeleton.FindBone("lfemur")).status().code(),
      absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(FindLegChain(f.skeleton, 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(FindLegChain(f.skeleton, 999).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LegIkTest, HitsAReachableTargetChangingOnlyTheThighAndKnee) {
  const LegFixture& f = Fixture();
  for (const Vec3& offset :
       {Vec3(0.05, 0.0, -0.04), Vec3(-0.08, 0.02, 0.03), Vec3(0, 0.1, 0)}) {
    std::vector<double> pose = f.pose;
    const Vec3 target = Ankle(f, pose) + offset;
    const Vec3 reached = Reach(f, target, &pose);
    EXPECT_LT((reached - target).norm(), 1e-9) << offset.transpose();
    EXPECT_LT((Ankle(f, pose) - target).norm(), 1e-9) << offset.transpose();
    for (size_t c = 0; c < pose.size(); ++c) {
      const int bone = c < 3 ? -1 : static_cast<int>(c - 3) / 3;
      if (bone == f.leg.thigh || bone == f.leg.shin) continue;
      EXPECT_EQ(pose[c], f.pose[c]) << "channel " << c;
    }
    const double knee = KneeDegrees(f, pose);
    EXPECT_GE(knee, -10);
    EXPECT_LE(knee, 170);
  }
}

TEST(LegIkTest, LeavesThePoseAloneWhenTheAnkleIsOnTarget) {
  const LegFixture& f = Fixture();
  std::vector<double> pose = f.pose;
  Reach(f, Ankle(f, pose), &pose);
  for (size_t c = 0; c < pose.size(); ++c)
    EXPECT_NEAR(pose[c], f.pose[c], 1e-9) << c;
}

TEST(LegIkTest, AChainWhoseShinIsNotAHingeChangesNothing) {
  const LegFixture& f = Fixture();
  // lhipjoint -> lfemur: the "shin" has three dofs.
  const LegChain not_a_leg{f.hip_bone, f.leg.thigh};
  const int parent = f.skeleton.bones[f.hip_bone].parent;
  std::vector<double> pose = f.pose;
  const std::vector<Vec3> joints =
      mocap::JointWorldPositions(f.skeleton, pose.data());
  const Vec3 reached = ReachWithLeg(
      f.skeleton, not_a_leg, WorldRotation(f.skeleton, parent, pose.data()),
      joints[parent], joints[f.leg.thigh] + Vec3(0.1, 0, 0), pose.data());
  EXPECT_EQ(pose, f.pose);
  EXPECT_LT((reached - joints[f.leg.thigh]).norm(), 1e-9);
}

TEST(LegIkTest, ReachesTowardsAnUnreachableTargetWithoutHyperextending) {
  const LegFixture& f = Fixture();
  std::vector<double> pose = f.pose;
  const double knee_before = KneeDegrees(f, pose);
  const Vec3 hip =
      mocap::JointWorldPositions(f.skeleton, pose.data())[f.hip_bone];
  const Vec3 target = hip + Vec3(0.3, -2.0, 0.2);  // far beyond the leg
  const Vec3 reached = Reach(f, target, &pose);
  ASSERT_TRUE(reached.allFinite());
  // Pointed straight at it, as far as a knee no straighter than the rest pose
  // (0 degrees) allows.
  EXPECT_LT(
      (reached - hip).normalized().cross((target - hip).normalized()).norm(),
      1e-9);
  EXPECT_LT((reached - hip).norm(), (target - hip).norm());
  const double knee = KneeDegrees(f, pose);
  EXPECT_GE(knee, std::min(knee_before, 0.0) - 1e-9);
  const mocap::Bone& thigh = f.skeleton.bones[f.leg.thigh];
  const mocap::Bone& shin = f.skeleton.bones[f.leg.shin];
  EXPECT_GT((reached - hip).norm(),
            0.95 * (thigh.bone_vector.norm() + shin.bone_vector.norm()));
}

}  // namespace
}  // namespace stylemotion
