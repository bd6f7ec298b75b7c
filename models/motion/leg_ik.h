// Analytic two-bone inverse kinematics for a leg whose knee is a hinge: used by
// the foot-contact cleanup (foot_contact.h) to hold a planted foot where it
// touched down when moving the root alone cannot (both feet down, the legs
// disagreeing).
//
// The knee keeps its single dof: its angle is solved in closed form so the
// hip-to-ankle distance matches the target's (the squared distance is a
// sinusoid in the knee angle), clamped to the ASF limits. The thigh then turns
// by the smallest rotation that points the ankle at the target; it has three
// dofs in the CMU skeleton, so any rotation is a valid pose. Nothing below the
// knee changes its local rotation.
#ifndef STYLEMOTION_MODELS_MOTION_LEG_IK_H_
#define STYLEMOTION_MODELS_MOTION_LEG_IK_H_

#include "absl/status/statusor.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion {

struct LegChain {
  int thigh = -1;  // e.g. lfemur: three rotational dofs, child of the hip bone
  int shin = -1;   // e.g. ltibia: child of the thigh, one rotational dof
};

// The chain ending at `shin` (its end point is the ankle). Fails unless the
// shin has exactly one rotational dof and a parent that is not the root.
absl::StatusOr<LegChain> FindLegChain(const mocap::Skeleton& skeleton,
                                      int shin);

// Rewrites the thigh's and shin's rotations in `pose_row` so the shin's end
// point moves to `target` (world, metres), as closely as the leg's length and
// the knee's limits allow. `parent_world` is the world rotation of the
// thigh's parent and `hip` the thigh's start point, both from forward
// kinematics of the same pose row. Returns where the ankle ends up. A chain
// whose shin is not a one-dof hinge (not from FindLegChain) changes nothing.
Vec3 ReachWithLeg(const mocap::Skeleton& skeleton, const LegChain& leg,
                  const Mat3& parent_world, const Vec3& hip, const Vec3& target,
                  double* pose_row);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MOTION_LEG_IK_H_
