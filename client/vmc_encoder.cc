#include "client/vmc_encoder.h"

#include <cmath>
#include <string_view>

#include "absl/strings/str_cat.h"
#include "client/osc_packet.h"

namespace stylemotion::client {
namespace {

struct Vec {
  double x = 0, y = 0, z = 0;
};
struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};

Quat Multiply(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
          a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

Quat Conjugate(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }

Vec Rotate(const Quat& q, const Vec& v) {
  const Quat p = Multiply(Multiply(q, {0, v.x, v.y, v.z}), Conjugate(q));
  return {p.x, p.y, p.z};
}

Quat Normalized(const v1::Quat& q) {
  const double n =
      std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  if (!(n > 0)) return {};
  return {q.w() / n, q.x() / n, q.y() / n, q.z() / n};
}

Vec Of(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

// World pivot and rotation of every CMU joint of the frame.
struct JointPoses {
  std::vector<Vec> position;
  std::vector<Quat> rotation;
};

JointPoses Kinematics(const v1::Skeleton& skeleton, const v1::Frame& frame) {
  const int n = skeleton.joints_size();
  JointPoses poses{std::vector<Vec>(n), std::vector<Quat>(n)};
  for (int j = 0; j < n; ++j) {
    const Quat local = Normalized(frame.joint_rotations(j));
    const int parent = skeleton.joints(j).parent();
    if (parent < 0) {
      poses.position[j] = Of(frame.root_position());
      poses.rotation[j] = local;
      continue;
    }
    const Vec offset =
        Rotate(poses.rotation[parent], Of(skeleton.joints(j).rest_offset()));
    const Vec& p = poses.position[parent];
    poses.position[j] = {p.x + offset.x, p.y + offset.y, p.z + offset.z};
    poses.rotation[j] = Multiply(poses.rotation[parent], local);
  }
  return poses;
}

std::string Transform(std::string_view address, std::string_view name,
                      const Vec& p, const Quat& q) {
  return OscMessage(address)
      .String(name)
      .Float(static_cast<float>(p.x))
      .Float(static_cast<float>(p.y))
      .Float(static_cast<float>(p.z))
      .Float(static_cast<float>(q.x))
      .Float(static_cast<float>(q.y))
      .Float(static_cast<float>(q.z))
      .Float(static_cast<float>(q.w))
      .Bytes();
}

}  // namespace

const std::array<HumanoidBone, 22> kCmuHumanoidBones = {{
    {"Hips", "root", -1},
    {"Spine", "lowerback", 0},
    {"Chest", "upperback", 1},
    {"UpperChest", "thorax", 2},
    {"Neck", "lowerneck", 3},
    {"Head", "head", 4},
    {"LeftShoulder", "lclavicle", 3},
    {"LeftUpperArm", "lhumerus", 6},
    {"LeftLowerArm", "lradius", 7},
    {"LeftHand", "lwrist", 8},
    {"RightShoulder", "rclavicle", 3},
    {"RightUpperArm", "rhumerus", 10},
    {"RightLowerArm", "rradius", 11},
    {"RightHand", "rwrist", 12},
    {"LeftUpperLeg", "lfemur", 0},
    {"LeftLowerLeg", "ltibia", 14},
    {"LeftFoot", "lfoot", 15},
    {"LeftToes", "ltoes", 16},
    {"RightUpperLeg", "rfemur", 0},
    {"RightLowerLeg", "rtibia", 18},
    {"RightFoot", "rfoot", 19},
    {"RightToes", "rtoes", 20},
}};

absl::StatusOr<VmcEncoder> VmcEncoder::Create(const v1::Skeleton& skeleton) {
  if (skeleton.coordinates() != v1::COORDINATE_SYSTEM_UNITY) {
    return absl::InvalidArgumentError(
        "VMC bones are in Unity coordinates: open the session with "
        "COORDINATE_SYSTEM_UNITY");
  }
  VmcEncoder encoder(skeleton);
  // RIG_HUMANOID sessions name their bones as Unity does.
  encoder.humanoid_ = skeleton.joints_size() > 0 &&
                      skeleton.joints(0).name() == kCmuHumanoidBones[0].unity;
  for (size_t b = 0; b < kCmuHumanoidBones.size(); ++b) {
    const char* name = encoder.humanoid_ ? kCmuHumanoidBones[b].unity
                                         : kCmuHumanoidBones[b].cmu;
    int found = -1;
    for (int j = 0; j < skeleton.joints_size(); ++j) {
      if (skeleton.joints(j).name() == name) found = j;
    }
    if (found < 0) {
      return absl::FailedPreconditionError(
          absl::StrCat("the skeleton has no joint '", name,
                       "' for the humanoid bone ", kCmuHumanoidBones[b].unity,
                       " (VMC needs a CMU skeleton or RIG_HUMANOID)"));
    }
    encoder.joint_of_bone_[b] = found;
  }
  return encoder;
}

absl::StatusOr<std::string> VmcEncoder::Encode(const v1::Frame& frame,
                                               bool world_check) const {
  const int n = skeleton_.joints_size();
  if (frame.joint_rotations_size() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("the frame has ", frame.joint_rotations_size(),
                     " joint rotations for ", n, " joints"));
  }
  if (world_check && frame.world_positions_size() != n) {
    return absl::FailedPreconditionError(
        "the world check needs Frame.world_positions "
        "(OpenSession.include_world_positions)");
  }
  const JointPoses poses = Kinematics(skeleton_, frame);
  std::vector<std::string> messages;
  messages.push_back(Transform("/VMC/Ext/Root/Pos", "root", {}, {}));
  for (size_t b = 0; b < kCmuHumanoidBones.size(); ++b) {
    const int j = joint_of_bone_[b];
    Vec position = poses.position[j];
    Quat rotation = poses.rotation[j];
    if (const int parent = kCmuHumanoidBones[b].parent; parent >= 0) {
      const int p = joint_of_bone_[parent];
      const Quat inverse = Conjugate(poses.rotation[p]);
      const Vec& from = poses.position[p];
      position = Rotate(inverse, {position.x - from.x, position.y - from.y,
                                  position.z - from.z});
      rotation = Multiply(inverse, rotation);
    }
    messages.push_back(Transform(
        "/VMC/Ext/Bone/Pos", kCmuHumanoidBones[b].unity, position, rotation));
  }
  if (world_check) {
    for (size_t b = 0; b < kCmuHumanoidBones.size(); ++b) {
      // A humanoid's world positions are its pivots; the model rig's are its
      // bones' end points, so a joint's pivot is its parent's.
      const int j = joint_of_bone_[b];
      const int parent = skeleton_.joints(j).parent();
      const v1::Vec3& p = humanoid_    ? frame.world_positions(j)
                          : parent < 0 ? frame.root_position()
                                       : frame.world_positions(parent);
      messages.push_back(OscMessage("/StyleMotion/Bone/World")
                             .String(kCmuHumanoidBones[b].unity)
                             .Float(p.x())
                             .Float(p.y())
                             .Float(p.z())
                             .Bytes());
    }
  }
  messages.push_back(OscMessage("/VMC/Ext/OK").Int(1).Bytes());
  messages.push_back(OscMessage("/VMC/Ext/T")
                         .Float(static_cast<float>(frame.time_seconds()))
                         .Bytes());
  return OscBundle(messages);
}

}  // namespace stylemotion::client
