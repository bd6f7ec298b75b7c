// Maps the server's domain types (server/types.h, models/) to stylemotion.v1
// messages, and absl::Status to grpc::Status. Requests go the other way in
// server/requests.h.
//
// Coordinate systems. Native is the mocap's own frame: right-handed, Y up,
// metres, and a character at heading 0 faces +Z with its left side towards +X.
// A session in another system gets every position, offset and rotation through
// one basis change M:
//   p' = s * M * p   (s = 1 for metres, 100 for centimetres)
//   R' = M * R * M^T (M is a reflection, so R' is again a proper rotation)
// with
//   Unity  (LH, Y up, Z forward, m):  (x, y, z) -> (-x, y, z)
//   Unreal (LH, Z up, X forward, cm): (x, y, z) -> 100 * (z, -x, y)
// so native forward (+Z) is Unity +Z and Unreal +X, native up is Unity +Y and
// Unreal +Z, and the character's right is Unity +X and Unreal +Y. Quaternions
// are those of R' with w >= 0; rotating a vector given in the session's
// coordinates by them (q v q*) applies the converted rotation.
#ifndef STYLEMOTION_SERVER_CONVERSIONS_H_
#define STYLEMOTION_SERVER_CONVERSIONS_H_

#include <grpcpp/support/status.h>

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "models/generate/generator.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"
#include "models/model/model.h"
#include "server/model_registry.h"
#include "server/types.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::server {

namespace v1 = ::stylemotion::v1;

// ---- Status ----------------------------------------------------------------
// absl and gRPC share the google.rpc codes: a code cast plus the message.
// The status a client sees. Messages are cut to 1 KiB: they echo request
// values (names), and a long one would overflow the client's metadata limit.
grpc::Status ToGrpcStatus(const absl::Status& status);
// `message` cut to 1 KiB, saying how much was left out (also for log lines).
std::string BoundedMessage(absl::string_view message);

// ---- Coordinates -----------------------------------------------------------
struct CoordinateTransform {
  Mat3 basis = Mat3::Identity();  // M
  double scale = 1;               // s
};
CoordinateTransform TransformFor(CoordinateSystem coordinates);
Vec3 ConvertPosition(const CoordinateTransform& transform, const Vec3& p);
// The inverse: a point (or, `direction`, a vector) in the session's
// coordinates back to the native frame.
Vec3 ToNative(const CoordinateTransform& transform, const Vec3& p,
              bool direction = false);
Mat3 ConvertRotation(const CoordinateTransform& transform, const Mat3& r);
// Unit quaternion of a rotation matrix, w >= 0.
Quat RotationToQuat(const Mat3& r);
v1::CoordinateSystem CoordinatesToProto(CoordinateSystem coordinates);
// Into the proto's floats.
void SetVec3(const Vec3& v, v1::Vec3* out);
void SetQuat(const Quat& q, v1::Quat* out);

// ---- Discovery -------------------------------------------------------------
// The proto enum of a mode (also for request errors that list the modes).
v1::InterpolationMode ModeToProto(InterpolationMode mode);
// The interpolation modes the generator runs for this model's kind.
std::vector<InterpolationMode> SupportedModes(const StyleModel& model);
void FillSkeleton(const mocap::Skeleton& skeleton, CoordinateSystem coordinates,
                  v1::Skeleton* out);
void FillModelInfo(const HostedModel& hosted, bool include_skeleton,
                   v1::ModelInfo* out);

// ---- Responses -------------------------------------------------------------
// Weights > 0 only, in model style order.
void FillStyleWeights(const StyleModel& model,
                      const std::vector<float>& weights,
                      google::protobuf::RepeatedPtrField<v1::StyleWeight>* out);
v1::ModelKind KindToProto(ModelKind kind);
v1::Frame::Locomotion LocomotionToProto(LocomotionState state);
void FillEvent(const SessionNotice& notice, v1::SessionEvent* out);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_CONVERSIONS_H_
