// The CMU skeleton retargeted to a humanoid rig in T-pose, as engines'
// humanoids (Unity's Mecanim, VRM avatars, the VMC protocol) expect it: 22
// bones with Unity's HumanBodyBones names, each the pivot of one CMU joint,
// and a rest pose in which every rotation is the identity, the spine, neck and
// head point up, the arms out to the sides, the legs down and the feet forward
// (CMU's own rest pose has its arms hanging at an angle and its feet pitched).
// docs/design/retargeting.md has the map and the math.
//
// Each rig bone keeps its CMU segment's length, and each frame's rotations
// point every segment where CMU's points (a swing onto the segment's chord on
// top of the CMU joint's rotation), so forward kinematics of the rig puts every
// mapped pivot where the CMU pose has it: engines whose avatars have other
// proportions scale, as they do for any humanoid animation.
#ifndef STYLEMOTION_MODELS_MOCAP_HUMANOID_RIG_H_
#define STYLEMOTION_MODELS_MOCAP_HUMANOID_RIG_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::mocap {

inline constexpr int kHumanoidBones = 22;

struct HumanoidBone {
  std::string name;   // e.g. "LeftUpperLeg"
  int parent = -1;    // index into HumanoidRig::bones(); -1 for Hips
  int cmu_joint = 0;  // the CMU bone whose pivot it is
  Vec3 rest_offset = Vec3::Zero();  // from the parent's pivot, T-pose, metres
  Vec3 end_offset = Vec3::Zero();   // leaves (head, hands, toes): their end
};

class HumanoidRig {
 public:
  // Fails (naming the joint) when `cmu` lacks a CMU joint the rig maps.
  static absl::StatusOr<HumanoidRig> Create(const Skeleton& cmu);

  const std::array<HumanoidBone, kHumanoidBones>& bones() const {
    return bones_;
  }

  // One pose row of the CMU skeleton as the rig's local rotations (bone 0,
  // Hips: its world rotation; its position is the pose row's root position).
  void Retarget(const double* pose_row,
                std::array<Mat3, kHumanoidBones>* local) const;

  // Forward kinematics of the rig: every bone's pivot (world, metres).
  std::array<Vec3, kHumanoidBones> Pivots(
      const Vec3& root, const std::array<Mat3, kHumanoidBones>& local) const;

 private:
  explicit HumanoidRig(const Skeleton& cmu) : cmu_(cmu) {}
  struct Segment {
    int end_joint = -1;              // the CMU bone whose pivot ends it, or
    bool to_end = false;             // the end point of `end_joint` itself
    Vec3 direction = Vec3::UnitY();  // T-pose direction
    Mat3 offset = Mat3::Identity();  // T-pose direction -> CMU rest segment
  };
  Skeleton cmu_;
  std::array<HumanoidBone, kHumanoidBones> bones_;
  std::array<Segment, kHumanoidBones> segments_;
};

}  // namespace stylemotion::mocap

#endif  // STYLEMOTION_MODELS_MOCAP_HUMANOID_RIG_H_
