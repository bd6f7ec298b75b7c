// The CMU skeleton retargeted to the T-pose humanoid rig (humanoid_rig.h), on
// subject 105's skeleton and a real clip: the rig's rest pose is a T-pose
// (arms out, legs down, spine up), and forward kinematics of every
// retargeted frame puts every mapped pivot and the head's, hands' and toes'
// end points where the CMU pose has them.
#include "models/mocap/humanoid_rig.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "absl/strings/str_format.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/mocap/amc.h"
#include "tests/models/mocap/mocap_test_util.h"

namespace stylemotion::mocap {
namespace {

using testing::DataPath;

Skeleton Subject105() {
  absl::StatusOr<Skeleton> skeleton = ReadAsf(DataPath("105.asf"));
  EXPECT_TRUE(skeleton.ok()) << skeleton.status();
  return skeleton.ok() ? *std::move(skeleton) : Skeleton{};
}

// The CMU bone whose end point ends each leaf of the rig.
const std::map<std::string, std::string> kEndJoint = {{"Head", "head"},
                                                      {"LeftHand", "lhand"},
                                                      {"RightHand", "rhand"},
                                                      {"LeftToes", "ltoes"},
                                                      {"RightToes", "rtoes"}};

int BoneIndex(const Skeleton& s, const std::string& name) {
  for (int b = 0; b < s.num_bones(); ++b) {
    if (s.bones[b].name == name) return b;
  }
  return -1;
}

int Find(const HumanoidRig& rig, const std::string& name) {
  for (int b = 0; b < kHumanoidBones; ++b) {
    if (rig.bones()[b].name == name) return b;
  }
  return -1;
}

TEST(HumanoidRig, TheRestPoseIsATPose) {
  absl::StatusOr<HumanoidRig> rig = HumanoidRig::Create(Subject105());
  ASSERT_TRUE(rig.ok()) << rig.status();
  const auto& bones = rig->bones();
  // Arms along x (left and right opposite), legs down, the spine up.
  for (const char* name :
       {"LeftLowerArm", "LeftHand", "RightLowerArm", "RightHand"}) {
    const Vec3& o = bones[Find(*rig, name)].rest_offset;
    EXPECT_NEAR(std::abs(o.x()), o.norm(), 1e-9) << name;
  }
  EXPECT_LT(bones[Find(*rig, "LeftLowerArm")].rest_offset.x() *
                bones[Find(*rig, "RightLowerArm")].rest_offset.x(),
            0);
  for (const char* name : {"LeftLowerLeg", "LeftFoot", "RightLowerLeg"}) {
    const Vec3& o = bones[Find(*rig, name)].rest_offset;
    EXPECT_NEAR(-o.y(), o.norm(), 1e-9) << name;
  }
  for (const char* name : {"Chest", "UpperChest", "Neck", "Head"}) {
    const Vec3& o = bones[Find(*rig, name)].rest_offset;
    EXPECT_NEAR(o.y(), o.norm(), 1e-9) << name;
  }
}

TEST(HumanoidRig, RetargetedFramesPutEveryPivotWhereTheClipHasIt) {
  const Skeleton skeleton = Subject105();
  absl::StatusOr<HumanoidRig> rig = HumanoidRig::Create(skeleton);
  ASSERT_TRUE(rig.ok()) << rig.status();
  absl::StatusOr<AmcMotion> motion = ReadAmc(DataPath("105_19.amc"), skeleton);
  ASSERT_TRUE(motion.ok()) << motion.status();
  const MatrixD poses = AmcToPoses(skeleton, *motion);
  std::array<double, kHumanoidBones> per_bone = {};
  std::map<std::string, double> end_error;
  for (Eigen::Index t = 0; t < poses.rows(); t += 7) {
    const std::vector<double> row(poses.row(t).data(),
                                  poses.row(t).data() + poses.cols());
    std::array<Mat3, kHumanoidBones> local;
    rig->Retarget(row.data(), &local);
    const Vec3 root(row[0], row[1], row[2]);
    const auto pivots = rig->Pivots(root, local);
    const std::vector<Vec3> ends = JointWorldPositions(skeleton, row.data());
    std::array<Mat3, kHumanoidBones> world;
    for (int b = 0; b < kHumanoidBones; ++b) {
      const HumanoidBone& bone = rig->bones()[b];
      world[b] = bone.parent < 0 ? local[b] : world[bone.parent] * local[b];
      const int parent = skeleton.bones[bone.cmu_joint].parent;
      const Vec3 want = parent < 0 ? root : ends[parent];
      per_bone[b] = std::max(per_bone[b], (pivots[b] - want).norm());
      if (bone.end_offset.norm() > 0) {  // head, hands, toes: the end too
        const int end = BoneIndex(skeleton, kEndJoint.at(bone.name));
        const double e =
            (pivots[b] + world[b] * bone.end_offset - ends[end]).norm();
        end_error[bone.name] = std::max(end_error[bone.name], e);
      }
    }
    // Every rotation stays a rotation.
    for (const Mat3& r : local) {
      EXPECT_NEAR((r * r.transpose() - Mat3::Identity()).norm(), 0, 1e-9);
    }
  }
  // Exact, but where one rig bone spans two CMU bones that bend against each
  // other (the Neck: lowerneck and upperneck; the hands: wrist and hand),
  // whose chord then changes length: the head's pivot and the hands' tips.
  for (int b = 0; b < kHumanoidBones; ++b) {
    const std::string& name = rig->bones()[b].name;
    std::printf(
        "%-14s pivot within %.1e m%s\n", name.c_str(), per_bone[b],
        end_error.count(name)
            ? absl::StrFormat(", end within %.1e m", end_error[name]).c_str()
            : "");
    EXPECT_LT(per_bone[b], name == "Head" ? 5e-3 : 1e-9) << name;
  }
  EXPECT_LT(end_error["Head"], 5e-3);
  EXPECT_LT(end_error["LeftToes"], 1e-9);
  EXPECT_LT(end_error["RightToes"], 1e-9);
  EXPECT_LT(end_error["LeftHand"], 2.5e-2);
  EXPECT_LT(end_error["RightHand"], 2.5e-2);
}

TEST(HumanoidRig, ASkeletonWithoutTheCmuJointsIsRefused) {
  Skeleton skeleton;
  skeleton.bones.resize(1);
  skeleton.bones[0].name = "root";
  const absl::Status s = HumanoidRig::Create(skeleton).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(s.message()),
              ::testing::HasSubstr("no CMU joint 'lowerback'"));
}

}  // namespace
}  // namespace stylemotion::mocap
