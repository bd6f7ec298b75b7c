// BVH reader and writer. Written files open in Blender and MotionBuilder.
//
// Writer layout (cgspeed-style): one BVH joint per skeleton bone, placed at the
// bone's start (the root at its position), OFFSET = parent bone's bone_vector
// (cm or m, see BvhWriteOptions), channels Zrotation Xrotation Yrotation of the
// bone's local rotation L, plus one End Site per leaf carrying the leaf's
// bone_vector.
#ifndef STYLEMOTION_MODELS_MOCAP_BVH_H_
#define STYLEMOTION_MODELS_MOCAP_BVH_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::mocap {

struct BvhJoint {
  std::string name;
  int parent = -1;
  Vec3 offset = Vec3::Zero();
  std::vector<std::string> channels;  // e.g. "Xposition", "Zrotation"
  bool is_end_site = false;
};

struct BvhClip {
  std::vector<BvhJoint> joints;  // parents before children, end sites included
  double frame_time = 0.0;       // seconds
  MatrixD frames;  // frames x total channel count, BVH units/degrees
};

struct BvhWriteOptions {
  double units_per_metre = 1.0;  // 1 writes metres; 100 writes centimetres
};

absl::StatusOr<BvhClip> ParseBvh(std::string_view text);
absl::StatusOr<BvhClip> ReadBvh(const std::string& path);
std::string FormatBvh(const Skeleton& skeleton, const PoseMatrix& poses,
                      double fps, const BvhWriteOptions& options = {});
// Writes via a temporary file renamed into place.
absl::Status WriteBvh(const std::string& path, const Skeleton& skeleton,
                      const PoseMatrix& poses, double fps,
                      const BvhWriteOptions& options = {});

// World positions of every BVH joint (end sites included) at one frame, BVH
// units.
std::vector<Vec3> BvhJointWorldPositions(const BvhClip& clip, int frame);

}  // namespace stylemotion::mocap

#endif  // STYLEMOTION_MODELS_MOCAP_BVH_H_
