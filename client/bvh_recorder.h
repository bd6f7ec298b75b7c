// Records streamed or baked frames into a BVH file that uses the model's
// skeleton.
//
// Layout (the same as models/mocap/bvh.h writes): one ROOT/JOINT per
// Skeleton.joints entry, nested by parent, OFFSET = Joint.rest_offset, an End
// Site with Skeleton.end_offsets on every leaf. The ROOT has the channels
// "Xposition Yposition Zposition Zrotation Xrotation Yrotation", every other
// joint "Zrotation Xrotation Yrotation": intrinsic Z-X-Y Euler angles in
// degrees of Frame.joint_rotations (R = Rz * Rx * Ry, the rotation relative to
// the parent). The root's position channels are Frame.root_position - root
// rest_offset, so the root joint lands on root_position. Units are the
// session's: BVH files should be recorded in COORDINATE_SYSTEM_NATIVE
// (right-handed, Y up, metres), which Blender's BVH importer reads as is;
// Create() refuses the left-handed conventions.
//
// Not thread-safe; frames stay in memory (about 100 bytes per joint and frame)
// until Format()/Write().
#ifndef STYLEMOTION_CLIENT_BVH_RECORDER_H_
#define STYLEMOTION_CLIENT_BVH_RECORDER_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

class BvhRecorder {
 public:
  // Checks the skeleton: at least one joint, joint 0 is the only root, parents
  // come before children, names are unique and non-empty, end_offsets is empty
  // or one per joint, and the coordinates are native (or unspecified). `fps` >
  // 0.
  static absl::StatusOr<BvhRecorder> Create(const v1::Skeleton& skeleton,
                                            double fps);

  // Appends one frame. Needs one joint rotation per joint; rotations are
  // normalised (a zero quaternion is an error).
  absl::Status AddFrame(const v1::Frame& frame);

  int num_frames() const { return static_cast<int>(rows_.size()); }
  int num_joints() const { return static_cast<int>(names_.size()); }

  // The whole file.
  std::string Format() const;
  // Writes Format() to `path` through `path`.tmp renamed into place.
  absl::Status Write(const std::string& path) const;

 private:
  BvhRecorder() = default;

  double fps_ = 30.0;
  std::vector<std::string> names_;
  std::vector<int> parents_;
  std::vector<std::vector<int>> children_;
  std::vector<std::array<double, 3>> rest_offsets_;
  std::vector<std::array<double, 3>> end_offsets_;
  std::vector<int> file_order_;  // joints in the order their JOINTs are written
  // One row per frame: 3 root position values, then Z X Y degrees per joint in
  // file_order_.
  std::vector<std::vector<double>> rows_;
};

// Intrinsic Z-X-Y Euler angles (degrees, returned as {z, x, y}) of the unit
// quaternion (w, x, y, z): R = Rz(z) * Rx(x) * Ry(y). Exposed for tests.
std::array<double, 3> QuaternionToEulerZxyDegrees(double w, double x, double y,
                                                  double z);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_BVH_RECORDER_H_
