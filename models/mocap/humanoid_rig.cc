#include "models/mocap/humanoid_rig.h"

#include <Eigen/Geometry>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace stylemotion::mocap {
namespace {

enum class Way { kNone, kUp, kDown, kForward, kLeft, kRight };

// Per rig bone: name, parent, CMU joint, what ends its segment (the pivot of
// `end`, or with to_end the end point of `end`), its T-pose direction.
struct Spec {
  const char* name;
  int parent;
  const char* joint;
  const char* end;
  bool to_end;
  Way way;
};
constexpr Spec kSpecs[kHumanoidBones] = {
    {"Hips", -1, "root", "", false, Way::kNone},
    {"Spine", 0, "lowerback", "upperback", false, Way::kUp},
    {"Chest", 1, "upperback", "thorax", false, Way::kUp},
    {"UpperChest", 2, "thorax", "lowerneck", false, Way::kUp},
    {"Neck", 3, "lowerneck", "head", false, Way::kUp},
    {"Head", 4, "head", "head", true, Way::kUp},
    {"LeftShoulder", 3, "lclavicle", "lhumerus", false, Way::kLeft},
    {"LeftUpperArm", 6, "lhumerus", "lradius", false, Way::kLeft},
    {"LeftLowerArm", 7, "lradius", "lwrist", false, Way::kLeft},
    {"LeftHand", 8, "lwrist", "lhand", true, Way::kLeft},
    {"RightShoulder", 3, "rclavicle", "rhumerus", false, Way::kRight},
    {"RightUpperArm", 10, "rhumerus", "rradius", false, Way::kRight},
    {"RightLowerArm", 11, "rradius", "rwrist", false, Way::kRight},
    {"RightHand", 12, "rwrist", "rhand", true, Way::kRight},
    {"LeftUpperLeg", 0, "lfemur", "ltibia", false, Way::kDown},
    {"LeftLowerLeg", 14, "ltibia", "lfoot", false, Way::kDown},
    {"LeftFoot", 15, "lfoot", "ltoes", false, Way::kForward},
    {"LeftToes", 16, "ltoes", "ltoes", true, Way::kForward},
    {"RightUpperLeg", 0, "rfemur", "rtibia", false, Way::kDown},
    {"RightLowerLeg", 18, "rtibia", "rfoot", false, Way::kDown},
    {"RightFoot", 19, "rfoot", "rtoes", false, Way::kForward},
    {"RightToes", 20, "rtoes", "rtoes", true, Way::kForward},
};

// World rotation and pivot of every CMU bone, and its end point.
struct CmuPose {
  std::vector<Mat3> world;
  std::vector<Vec3> pivot, end;
};

CmuPose Kinematics(const Skeleton& s, const double* pose_row) {
  const int n = s.num_bones();
  CmuPose pose{std::vector<Mat3>(n), std::vector<Vec3>(n),
               std::vector<Vec3>(n)};
  for (int b = 0; b < n; ++b) {
    const int p = s.bones[b].parent;
    const Mat3 local = LocalRotation(s, b, pose_row);
    pose.world[b] = p < 0 ? local : pose.world[p] * local;
    pose.pivot[b] =
        p < 0 ? Vec3(pose_row[0], pose_row[1], pose_row[2]) : pose.end[p];
    pose.end[b] = pose.pivot[b] + pose.world[b] * s.bones[b].bone_vector;
  }
  return pose;
}

// The rotation turning unit vector a onto unit vector b (the shortest arc).
Mat3 Swing(const Vec3& a, const Vec3& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

int FindBone(const Skeleton& s, const char* name) {
  for (int b = 0; b < s.num_bones(); ++b) {
    if (s.bones[b].name == name) return b;
  }
  return -1;
}

}  // namespace

absl::StatusOr<HumanoidRig> HumanoidRig::Create(const Skeleton& cmu) {
  HumanoidRig rig(cmu);
  std::vector<double> rest(cmu.pose_size(), 0.0);
  const CmuPose pose = Kinematics(cmu, rest.data());
  std::array<int, kHumanoidBones> joint, end;
  for (int b = 0; b < kHumanoidBones; ++b) {
    joint[b] = FindBone(cmu, kSpecs[b].joint);
    end[b] = kSpecs[b].end[0] ? FindBone(cmu, kSpecs[b].end) : joint[b];
    if (joint[b] < 0 || end[b] < 0) {
      return absl::FailedPreconditionError(
          absl::StrCat("the skeleton has no CMU joint '",
                       joint[b] < 0 ? kSpecs[b].joint : kSpecs[b].end,
                       "' for the humanoid ", kSpecs[b].name));
    }
  }
  // Which way is left and forward in this skeleton's rest pose.
  const double left =
      (pose.pivot[joint[7]] - pose.pivot[joint[11]]).x() >= 0 ? 1 : -1;
  const double forward =
      (pose.end[joint[17]] - pose.pivot[joint[16]]).z() >= 0 ? 1 : -1;
  for (int b = 0; b < kHumanoidBones; ++b) {
    HumanoidBone& bone = rig.bones_[b];
    Segment& segment = rig.segments_[b];
    bone.name = kSpecs[b].name;
    bone.parent = kSpecs[b].parent;
    bone.cmu_joint = joint[b];
    segment.end_joint = kSpecs[b].end[0] ? end[b] : -1;
    segment.to_end = kSpecs[b].to_end;
    switch (kSpecs[b].way) {
      case Way::kNone:
      case Way::kUp:
        segment.direction = Vec3::UnitY();
        break;
      case Way::kDown:
        segment.direction = -Vec3::UnitY();
        break;
      case Way::kForward:
        segment.direction = forward * Vec3::UnitZ();
        break;
      case Way::kLeft:
        segment.direction = left * Vec3::UnitX();
        break;
      case Way::kRight:
        segment.direction = -left * Vec3::UnitX();
        break;
    }
    if (segment.end_joint >= 0) {
      const Vec3 chord =
          (segment.to_end ? pose.end[end[b]] : pose.pivot[end[b]]) -
          pose.pivot[joint[b]];
      if (chord.norm() > 1e-9)
        segment.offset = Swing(segment.direction, chord.normalized());
      if (segment.to_end) bone.end_offset = segment.offset.transpose() * chord;
    }
    if (bone.parent >= 0) {
      bone.rest_offset =
          rig.segments_[bone.parent].offset.transpose() *
          (pose.pivot[joint[b]] - pose.pivot[joint[bone.parent]]);
    }
  }
  return rig;
}

void HumanoidRig::Retarget(const double* pose_row,
                           std::array<Mat3, kHumanoidBones>* local) const {
  const CmuPose pose = Kinematics(cmu_, pose_row);
  std::array<Mat3, kHumanoidBones> world;
  for (int b = 0; b < kHumanoidBones; ++b) {
    const Segment& segment = segments_[b];
    const int j = bones_[b].cmu_joint;
    world[b] = pose.world[j] * segment.offset;
    if (segment.end_joint >= 0) {
      const Vec3 chord = (segment.to_end ? pose.end[segment.end_joint]
                                         : pose.pivot[segment.end_joint]) -
                         pose.pivot[j];
      if (chord.norm() > 1e-9) {
        world[b] = Swing((world[b] * segment.direction).normalized(),
                         chord.normalized()) *
                   world[b];
      }
    }
    const int p = bones_[b].parent;
    (*local)[b] = p < 0 ? world[b] : world[p].transpose() * world[b];
  }
}

std::array<Vec3, kHumanoidBones> HumanoidRig::Pivots(
    const Vec3& root, const std::array<Mat3, kHumanoidBones>& local) const {
  std::array<Vec3, kHumanoidBones> pivot;
  std::array<Mat3, kHumanoidBones> world;
  for (int b = 0; b < kHumanoidBones; ++b) {
    const int p = bones_[b].parent;
    world[b] = p < 0 ? local[b] : world[p] * local[b];
    pivot[b] = p < 0 ? root : pivot[p] + world[p] * bones_[b].rest_offset;
  }
  return pivot;
}

}  // namespace stylemotion::mocap
