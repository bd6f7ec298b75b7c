// Acclaim ASF skeletons and the pose representation every other module uses.
//
// Conventions (column vectors throughout):
//  * Bones are stored parents-before-children, in depth-first order of the ASF
//    :hierarchy (children in the order listed there). Index 0 is the root.
//  * A bone's local rotation is L = C * R_dof * C^-1, where C is the ASF `axis`
//    rotation and R_dof is built from the AMC dof values in the order the ASF
//    `dof` line lists them (first listed applied first: R_dof = R_last * ... *
//    R_first).
//  * World rotation: W(bone) = W(parent) * L(bone). A bone's end point is
//    end(parent) + W(bone) * bone_vector, with bone_vector = direction * length
//    in metres (the ASF rest frame is the world frame).
//  * Lengths and translations are metres: ASF units * (1 / length) * 0.0254,
//  CMU's
//    conversion (`:units length 0.45`).
#ifndef STYLEMOTION_MODELS_MOCAP_SKELETON_H_
#define STYLEMOTION_MODELS_MOCAP_SKELETON_H_

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "models/math/eigen_types.h"

namespace stylemotion::mocap {

enum class DofKind { kTx, kTy, kTz, kRx, kRy, kRz };

struct Bone {
  std::string name;
  int parent = -1;  // -1 for the root
  Vec3 bone_vector =
      Vec3::Zero();  // direction * length, metres; zero for the root
  Mat3 axis = Mat3::Identity();  // C
  std::vector<DofKind> dofs;     // in ASF order; the root lists its 6 channels
  std::vector<std::array<double, 2>> limits;  // degrees, one per rotational dof
};

struct Skeleton {
  std::string name;
  std::vector<Bone> bones;  // bones[0] is the root
  double length_to_metres = 0.0254 / 0.45;
  Vec3 root_position = Vec3::Zero();  // metres
  Vec3 root_orientation_deg = Vec3::Zero();

  int num_bones() const { return static_cast<int>(bones.size()); }
  // Index of the bone with that name, or -1.
  int FindBone(std::string_view name) const;
  // Size of a pose row: 3 root translation + 3 exp-map per bone (root
  // included).
  int pose_size() const { return 3 + 3 * num_bones(); }
};

// Parses ASF text (CRLF-safe). Errors name the line and what was wrong.
absl::StatusOr<Skeleton> ParseAsf(std::string_view text);
absl::StatusOr<Skeleton> ReadAsf(const std::string& path);

// A pose row (length Skeleton::pose_size()):
//   [0..2]   root position in metres (world)
//   [3..5]   exp-map of the root's world rotation W(root)
//   [3+3b..] for bone b >= 1: exp-map of R_dof (the dof rotation, C not folded
//   in)
// Exp-maps have angle in [0, pi].
using PoseMatrix = MatrixD;  // frames x pose_size()

// Rotation helpers (column-vector convention).
Mat3 ExpMapToRotation(const Vec3& r);
Vec3 RotationToExpMap(const Mat3& R);
// Rotation about one axis by `degrees`.
Mat3 AxisRotation(DofKind axis, double degrees);

// Local rotation L = C * R_dof * C^-1 of bone b >= 1 from a pose row; for b ==
// 0 the root's world rotation.
Mat3 LocalRotation(const Skeleton& skeleton, int bone, const double* pose_row);

// World positions of every bone's end point (the root's is its position),
// metres.
std::vector<Vec3> JointWorldPositions(const Skeleton& skeleton,
                                      const double* pose_row);

}  // namespace stylemotion::mocap

#endif  // STYLEMOTION_MODELS_MOCAP_SKELETON_H_
