// A baked clip as binary glTF 2.0 (.glb) for engines and DCC tools: the
// skeleton as a tree of nodes (each joint a node at its rest offset), a box
// per bone skinned to its joint (a stand-in body, so the clip shows when
// opened), and one animation: every joint's rotation and the root's
// translation per frame, linearly interpolated. glTF is right-handed, Y up, in
// metres: the clip must be in native coordinates. The CLI's `bake --gltf`.
#ifndef STYLEMOTION_CLIENT_GLTF_WRITER_H_
#define STYLEMOTION_CLIENT_GLTF_WRITER_H_

#include <string>

#include "absl/status/statusor.h"
#include "google/protobuf/repeated_field.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

namespace v1 = ::stylemotion::v1;

// The .glb bytes; fails on a skeleton or frames it cannot write (not native,
// no frames, a frame whose rotations do not match the joints).
absl::StatusOr<std::string> EncodeGlb(
    const v1::Skeleton& skeleton,
    const google::protobuf::RepeatedPtrField<v1::Frame>& frames, double fps,
    const std::string& clip_name);

// EncodeGlb written to `path` through a renamed temporary.
absl::Status WriteGlb(
    const v1::Skeleton& skeleton,
    const google::protobuf::RepeatedPtrField<v1::Frame>& frames, double fps,
    const std::string& clip_name, const std::string& path);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_GLTF_WRITER_H_
