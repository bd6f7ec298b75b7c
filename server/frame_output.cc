#include "server/frame_output.h"

#include <array>

namespace stylemotion::server {

void FillHumanoidSkeleton(const mocap::HumanoidRig& rig,
                          CoordinateSystem coordinates, v1::Skeleton* out) {
  const CoordinateTransform t = TransformFor(coordinates);
  out->clear_joints();
  out->clear_end_offsets();
  for (const mocap::HumanoidBone& bone : rig.bones()) {
    v1::Joint* joint = out->add_joints();
    joint->set_name(bone.name);
    joint->set_parent(bone.parent);
    SetVec3(ConvertPosition(t, bone.rest_offset), joint->mutable_rest_offset());
    SetVec3(ConvertPosition(t, bone.end_offset), out->add_end_offsets());
  }
  out->set_euler_order("ZXY");
  out->set_coordinates(CoordinatesToProto(coordinates));
}

void FillHumanoidPose(const mocap::HumanoidRig& rig, const double* pose_row,
                      const CoordinateTransform& t, bool world_positions,
                      v1::Frame* out) {
  std::array<Mat3, mocap::kHumanoidBones> local;
  rig.Retarget(pose_row, &local);
  out->clear_joint_rotations();
  for (int b = 0; b < mocap::kHumanoidBones; ++b) {
    const Quat q = RotationToQuat(ConvertRotation(t, local[b]));
    SetQuat(q, out->add_joint_rotations());
    if (b == 0) SetQuat(q, out->mutable_root_rotation());
  }
  out->clear_world_positions();
  if (!world_positions) return;
  const Vec3 root(pose_row[0], pose_row[1], pose_row[2]);
  for (const Vec3& p : rig.Pivots(root, local)) {
    SetVec3(ConvertPosition(t, p), out->add_world_positions());
  }
}

// The model's own skeleton's pose: rotations, and on request the exp-map
// channels and every joint's end point.
void FillModelPose(const mocap::Skeleton& skeleton,
                   const std::vector<double>& pose_row,
                   const CoordinateTransform& t, const FrameOptions& options,
                   v1::Frame* out) {
  const double* pose = pose_row.data();
  out->clear_joint_rotations();
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    const Quat q = RotationToQuat(
        ConvertRotation(t, mocap::LocalRotation(skeleton, b, pose)));
    SetQuat(q, out->add_joint_rotations());
    if (b == 0) SetQuat(q, out->mutable_root_rotation());
  }
  out->clear_exp_map();
  if (options.include_exp_map) {
    out->mutable_exp_map()->Reserve(static_cast<int>(pose_row.size()));
    for (double v : pose_row) out->add_exp_map(static_cast<float>(v));
  }
  out->clear_world_positions();
  if (options.include_world_positions) {
    for (const Vec3& p : mocap::JointWorldPositions(skeleton, pose)) {
      SetVec3(ConvertPosition(t, p), out->add_world_positions());
    }
  }
}

void FillSessionSkeleton(const StyleModel& model, const FrameOptions& options,
                         v1::Skeleton* out) {
  if (options.humanoid_rig) {
    FillHumanoidSkeleton(*model.humanoid_rig, options.coordinates, out);
  } else {
    FillSkeleton(model.skeleton, options.coordinates, out);
  }
}

void FillFrame(const StyleModel& model, const GeneratedFrame& frame,
               const FrameOptions& options, v1::Frame* out) {
  const mocap::Skeleton& skeleton = model.skeleton;
  const CoordinateTransform t = TransformFor(options.coordinates);
  const double* pose = frame.pose.data();
  out->set_index(static_cast<uint64_t>(frame.index));
  out->set_time_seconds(static_cast<double>(frame.index) / model.fps);
  FillStyleWeights(model, frame.style, out->mutable_style());
  SetVec3(ConvertPosition(t, Vec3(pose[0], pose[1], pose[2])),
          out->mutable_root_position());
  if (options.humanoid_rig) {
    FillHumanoidPose(*model.humanoid_rig, pose, t,
                     options.include_world_positions, out);
  } else {
    FillModelPose(skeleton, frame.pose, t, options, out);
  }
  out->set_lateness_seconds(0);
  if (options.report_locomotion) {
    out->set_locomotion(LocomotionToProto(frame.locomotion));
    out->set_goal_arrived(frame.arrived);
  }
}

void FillStarted(const std::string& session_id, const SessionConfig& config,
                 uint64_t frame_limit, uint64_t rng_seed,
                 v1::SessionStarted* out) {
  const StyleModel& m = *config.model;
  out->set_session_id(session_id);
  out->set_model_id(config.model_id);
  out->set_kind(KindToProto(m.kind));
  out->set_mode(ModeToProto(config.generator.mode));
  out->set_fps(m.fps);
  out->set_frame_limit(frame_limit);
  out->set_rng_seed(rng_seed);
  FillSessionSkeleton(m, config.frame, out->mutable_skeleton());
  out->set_foot_contact_cleanup(config.generator.foot_contact_cleanup);
  out->set_hold_planted_feet(config.generator.hold_planted_feet);
  out->set_can_stop(
      GoalAbility::Of(m, config.generator.foot_contact_cleanup).stop);
}

}  // namespace stylemotion::server
