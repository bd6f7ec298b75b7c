// What a session's responses say about its motion: the skeleton it poses and
// each frame, in the session's coordinates, on the model's own rig or the
// T-pose humanoid (OpenSession.rig, models/mocap/humanoid_rig.h).
#ifndef STYLEMOTION_SERVER_FRAME_OUTPUT_H_
#define STYLEMOTION_SERVER_FRAME_OUTPUT_H_

#include <cstdint>
#include <string>
#include <vector>

#include "models/generate/generator.h"
#include "models/mocap/humanoid_rig.h"
#include "server/conversions.h"
#include "server/types.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::server {

// The skeleton a session's frames pose: the model's, or with
// FrameOptions::humanoid_rig the T-pose humanoid's.
void FillSessionSkeleton(const StyleModel& model, const FrameOptions& options,
                         v1::Skeleton* out);

// One generated frame in the session's coordinates. Lateness is left at 0.
void FillFrame(const StyleModel& model, const GeneratedFrame& frame,
               const FrameOptions& options, v1::Frame* out);

void FillStarted(const std::string& session_id, const SessionConfig& config,
                 uint64_t frame_limit, uint64_t rng_seed,
                 v1::SessionStarted* out);

// The humanoid's joints (its bones, parents first), rest offsets and the
// leaves' end offsets.
void FillHumanoidSkeleton(const mocap::HumanoidRig& rig,
                          CoordinateSystem coordinates, v1::Skeleton* out);

// The frame's root, joint rotations and (with `world_positions`) every bone's
// pivot (a humanoid's bones are transforms at their pivots, unlike the model
// rig's segments, whose end points world_positions gives).
void FillHumanoidPose(const mocap::HumanoidRig& rig, const double* pose_row,
                      const CoordinateTransform& t, bool world_positions,
                      v1::Frame* out);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_FRAME_OUTPUT_H_
