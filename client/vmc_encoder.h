// Frames of a session as VMC protocol bundles (OSC over UDP, osc_packet.h),
// for engines and tools that read it: EVMC4U (Unity), VMC4UE (Unreal), VTuber
// software. Per frame: /VMC/Ext/Root/Pos (the avatar root, at the origin),
// /VMC/Ext/Bone/Pos for each Unity humanoid bone (its position and rotation
// relative to its humanoid parent, Unity coordinates: left-handed, Y up,
// metres), /VMC/Ext/OK and /VMC/Ext/T (the frame's time).
//
// The bones come from a RIG_HUMANOID session (T-pose, Unity's names: what
// VRM-normalised avatars and EVMC4U expect; the CLI's `vmc` asks for it), or
// from the model's CMU skeleton under Unity's names (kCmuHumanoidBones; its
// rest pose stays CMU's). CMU joints between two mapped ones fold into the
// next mapped bone's local transform, so a receiver that chains the bones
// rebuilds every mapped joint where the server put it.
#ifndef STYLEMOTION_CLIENT_VMC_ENCODER_H_
#define STYLEMOTION_CLIENT_VMC_ENCODER_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

namespace v1 = ::stylemotion::v1;

struct HumanoidBone {
  const char* unity;  // Unity HumanBodyBones name, e.g. "LeftUpperLeg"
  const char* cmu;    // the CMU (ASF) joint whose pivot it is, e.g. "lfemur"
  int parent;         // index into kCmuHumanoidBones; -1 for Hips
};
extern const std::array<HumanoidBone, 22> kCmuHumanoidBones;

class VmcEncoder {
 public:
  // `skeleton` is SessionStarted's, in COORDINATE_SYSTEM_UNITY: RIG_HUMANOID's,
  // or the model's with every CMU joint of kCmuHumanoidBones.
  static absl::StatusOr<VmcEncoder> Create(const v1::Skeleton& skeleton);

  // One frame's bundle. With `world_check`, also /StyleMotion/Bone/World
  // (name, x, y, z) per bone: where the server's own forward kinematics put
  // the bone's pivot (Frame.world_positions, which the session must include),
  // for a receiver to check its rebuild against.
  absl::StatusOr<std::string> Encode(const v1::Frame& frame,
                                     bool world_check) const;

 private:
  explicit VmcEncoder(const v1::Skeleton& skeleton) : skeleton_(skeleton) {}
  v1::Skeleton skeleton_;
  std::array<int, 22> joint_of_bone_ = {};  // skeleton joint per bone
  bool humanoid_ = false;  // a RIG_HUMANOID skeleton (Unity's bone names)
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_VMC_ENCODER_H_
