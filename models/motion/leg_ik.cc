#include "models/motion/leg_ik.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;

Vec3 ExpMapAt(const double* pose_row, int bone) {
  return Vec3(pose_row[3 + 3 * bone], pose_row[4 + 3 * bone],
              pose_row[5 + 3 * bone]);
}

void SetExpMap(int bone, const Mat3& rotation, double* pose_row) {
  const Vec3 r = mocap::RotationToExpMap(rotation);
  for (int k = 0; k < 3; ++k) pose_row[3 + 3 * bone + k] = r[k];
}

// Index of the bone's only rotational dof in `dofs`, or -1.
int SingleRotationalDof(const mocap::Bone& bone) {
  int found = -1, count = 0;
  for (size_t i = 0; i < bone.dofs.size(); ++i) {
    const mocap::DofKind d = bone.dofs[i];
    if (d == mocap::DofKind::kRx || d == mocap::DofKind::kRy ||
        d == mocap::DofKind::kRz) {
      found = static_cast<int>(i);
      ++count;
    }
  }
  return count == 1 ? found : -1;
}

}  // namespace

absl::StatusOr<LegChain> FindLegChain(const mocap::Skeleton& skeleton,
                                      int shin) {
  if (shin < 1 || shin >= skeleton.num_bones()) {
    return absl::InvalidArgumentError(
        absl::StrCat("bone ", shin, " is not a shin of this skeleton"));
  }
  const mocap::Bone& bone = skeleton.bones[shin];
  if (SingleRotationalDof(bone) < 0) {
    return absl::FailedPreconditionError(absl::StrCat(
        "bone '", bone.name, "' is not a hinge (needs one rotational dof)"));
  }
  if (bone.parent < 1) {
    return absl::FailedPreconditionError(
        absl::StrCat("bone '", bone.name, "' has no thigh above it"));
  }
  return LegChain{bone.parent, shin};
}

Vec3 ReachWithLeg(const mocap::Skeleton& skeleton, const LegChain& leg,
                  const Mat3& parent_world, const Vec3& hip, const Vec3& target,
                  double* pose_row) {
  const mocap::Bone& thigh = skeleton.bones[leg.thigh];
  const mocap::Bone& shin = skeleton.bones[leg.shin];
  const int dof = SingleRotationalDof(shin);
  const Mat3 thigh_world =
      parent_world * mocap::LocalRotation(skeleton, leg.thigh, pose_row);
  if (dof < 0) {  // not a chain FindLegChain accepts: leave the pose alone
    const Mat3 shin_local = mocap::LocalRotation(skeleton, leg.shin, pose_row);
    return hip +
           thigh_world * (thigh.bone_vector + shin_local * shin.bone_vector);
  }
  const mocap::DofKind axis = shin.dofs[dof];
  const Mat3 shin_dof = mocap::ExpMapToRotation(ExpMapAt(pose_row, leg.shin));

  // With the knee turned by delta about its axis (R = R_axis(delta) * R_now),
  // |ankle - hip|^2 = l1^2 + l2^2 + 2 u . R_axis(delta) w, with u and w the
  // bone vectors in the knee's axis frame: k0 + k1 cos(delta) + k2 sin(delta).
  const Vec3 u = shin.axis.transpose() * thigh.bone_vector;
  const Vec3 w = shin_dof * shin.axis.transpose() * shin.bone_vector;
  const auto along = [&](double degrees) {
    return u.dot(mocap::AxisRotation(axis, degrees) * w);
  };
  const double at0 = along(0), at90 = along(90), at180 = along(180);
  const double k0 = 0.5 * (at0 + at180), k1 = 0.5 * (at0 - at180),
               k2 = at90 - k0;
  const double lengths =
      thigh.bone_vector.squaredNorm() + shin.bone_vector.squaredNorm();
  const double wanted = 0.5 * ((target - hip).squaredNorm() - lengths) - k0;
  const double amplitude = std::hypot(k1, k2);
  double delta = 0;  // radians
  if (amplitude > 1e-12) {
    const double phase = std::atan2(k2, k1);
    const double spread = std::acos(std::clamp(wanted / amplitude, -1.0, 1.0));
    // Of the two knee angles with that reach, the one nearer the current.
    const auto wrap = [](double a) { return std::remainder(a, 2 * kPi); };
    const double first = wrap(phase + spread), second = wrap(phase - spread);
    delta = std::abs(first) <= std::abs(second) ? first : second;
  }
  // The knee's angle about its axis now (exact for a one-dof pose), kept
  // within the ASF limits, and never straightened past the rest pose (0) or
  // the generated angle if that is already past it: reaching for a far lock
  // must not snap the knee into hyperextension.
  const Vec3 now = mocap::RotationToExpMap(shin_dof);
  const Vec3 axis_vector =
      mocap::RotationToExpMap(mocap::AxisRotation(axis, 1)).normalized();
  const double now_degrees = now.dot(axis_vector) * kRadToDeg;
  double lowest = std::min(now_degrees, 0.0), highest = 180;
  if (dof < static_cast<int>(shin.limits.size())) {
    lowest = std::max(lowest, shin.limits[dof][0]);
    highest = shin.limits[dof][1];
  }
  const double new_degrees =
      std::clamp(now_degrees + delta * kRadToDeg, lowest, highest);
  const Mat3 new_shin_dof =
      mocap::AxisRotation(axis, new_degrees - now_degrees) * shin_dof;
  SetExpMap(leg.shin, new_shin_dof, pose_row);

  // Turn the thigh so the ankle points at the target.
  const Mat3 shin_local = shin.axis * new_shin_dof * shin.axis.transpose();
  const Vec3 reach =
      thigh_world * (thigh.bone_vector + shin_local * shin.bone_vector);
  const Vec3 to_target = target - hip;
  if (reach.norm() < 1e-9 || to_target.norm() < 1e-9) return hip + reach;
  const Mat3 turn = Quat::FromTwoVectors(reach, to_target).toRotationMatrix();
  const Mat3 new_thigh_world = turn * thigh_world;
  const Mat3 new_thigh_local = parent_world.transpose() * new_thigh_world;
  SetExpMap(leg.thigh, thigh.axis.transpose() * new_thigh_local * thigh.axis,
            pose_row);
  return hip + turn * reach;
}

}  // namespace stylemotion
