#include "server/conversions.h"

#include <cmath>
#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"

namespace stylemotion::server {
namespace {

constexpr char kEulerOrder[] = "ZXY";

}  // namespace

v1::ModelKind KindToProto(ModelKind kind) {
  return kind == ModelKind::kHfcrbm ? v1::MODEL_KIND_HFCRBM
                                    : v1::MODEL_KIND_FCRBM;
}

v1::Frame::Locomotion LocomotionToProto(LocomotionState state) {
  switch (state) {
    case LocomotionState::kWalking:
      return v1::Frame::LOCOMOTION_WALKING;
    case LocomotionState::kTurning:
      return v1::Frame::LOCOMOTION_TURNING;
    case LocomotionState::kStopping:
      return v1::Frame::LOCOMOTION_STOPPING;
    case LocomotionState::kStanding:
      return v1::Frame::LOCOMOTION_STANDING;
    case LocomotionState::kStarting:
      return v1::Frame::LOCOMOTION_STARTING;
  }
  return v1::Frame::LOCOMOTION_UNSPECIFIED;
}

v1::CoordinateSystem CoordinatesToProto(CoordinateSystem coordinates) {
  switch (coordinates) {
    case CoordinateSystem::kNative:
      return v1::COORDINATE_SYSTEM_NATIVE;
    case CoordinateSystem::kUnity:
      return v1::COORDINATE_SYSTEM_UNITY;
    case CoordinateSystem::kUnreal:
      return v1::COORDINATE_SYSTEM_UNREAL;
  }
  return v1::COORDINATE_SYSTEM_NATIVE;
}

void SetVec3(const Vec3& v, v1::Vec3* out) {
  out->set_x(static_cast<float>(v.x()));
  out->set_y(static_cast<float>(v.y()));
  out->set_z(static_cast<float>(v.z()));
}

void SetQuat(const Quat& q, v1::Quat* out) {
  out->set_w(static_cast<float>(q.w()));
  out->set_x(static_cast<float>(q.x()));
  out->set_y(static_cast<float>(q.y()));
  out->set_z(static_cast<float>(q.z()));
}

v1::InterpolationMode ModeToProto(InterpolationMode mode) {
  return mode == InterpolationMode::kMultiPath
             ? v1::INTERPOLATION_MODE_MULTI_PATH
             : v1::INTERPOLATION_MODE_STYLE_LABEL;
}

std::string BoundedMessage(absl::string_view message) {
  constexpr size_t kMaxBytes = 1024;
  if (message.size() <= kMaxBytes) return std::string(message);
  return absl::StrCat(message.substr(0, kMaxBytes), "... (",
                      message.size() - kMaxBytes, " more bytes)");
}

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()),
                      BoundedMessage(status.message()));
}

CoordinateTransform TransformFor(CoordinateSystem coordinates) {
  CoordinateTransform t;
  switch (coordinates) {
    case CoordinateSystem::kNative:
      break;
    case CoordinateSystem::kUnity:
      t.basis << -1, 0, 0,  //
          0, 1, 0,          //
          0, 0, 1;
      break;
    case CoordinateSystem::kUnreal:
      t.basis << 0, 0, 1,  //
          -1, 0, 0,        //
          0, 1, 0;
      t.scale = 100;
      break;
  }
  return t;
}

Vec3 ConvertPosition(const CoordinateTransform& transform, const Vec3& p) {
  return transform.scale * (transform.basis * p);
}

Vec3 ToNative(const CoordinateTransform& transform, const Vec3& p,
              bool direction) {
  const Vec3 native = transform.basis.transpose() * p;
  return direction ? native : native / transform.scale;
}

Mat3 ConvertRotation(const CoordinateTransform& transform, const Mat3& r) {
  return transform.basis * r * transform.basis.transpose();
}

Quat RotationToQuat(const Mat3& r) {
  Quat q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

std::vector<InterpolationMode> SupportedModes(const StyleModel& model) {
  // The generator runs both modes for both kinds (models/generate/generator.h).
  return {InterpolationMode::kStyleLabel, InterpolationMode::kMultiPath};
}

void FillSkeleton(const mocap::Skeleton& skeleton, CoordinateSystem coordinates,
                  v1::Skeleton* out) {
  const CoordinateTransform t = TransformFor(coordinates);
  const int n = skeleton.num_bones();
  std::vector<bool> has_children(n, false);
  for (int b = 1; b < n; ++b) has_children[skeleton.bones[b].parent] = true;
  out->clear_joints();
  out->clear_end_offsets();
  for (int b = 0; b < n; ++b) {
    const mocap::Bone& bone = skeleton.bones[b];
    v1::Joint* joint = out->add_joints();
    joint->set_name(bone.name);
    joint->set_parent(bone.parent);
    // A joint sits at its bone's start, i.e. the end of its parent bone.
    const Vec3 offset = bone.parent < 0
                            ? Vec3::Zero()
                            : skeleton.bones[bone.parent].bone_vector;
    SetVec3(ConvertPosition(t, offset), joint->mutable_rest_offset());
    const Vec3 end = has_children[b] ? Vec3::Zero() : bone.bone_vector;
    SetVec3(ConvertPosition(t, end), out->add_end_offsets());
  }
  out->set_euler_order(kEulerOrder);
  out->set_coordinates(CoordinatesToProto(coordinates));
}

void FillModelInfo(const HostedModel& hosted, bool include_skeleton,
                   v1::ModelInfo* out) {
  const StyleModel& m = *hosted.model;
  out->set_id(hosted.id);
  out->set_kind(KindToProto(m.kind));
  for (const std::string& style : m.style_names) out->add_styles(style);
  out->set_fps(m.fps);
  for (InterpolationMode mode : SupportedModes(m))
    out->add_modes(ModeToProto(mode));
  for (const SeedClip& clip : m.seed_clips) {
    v1::SeedClipInfo* info = out->add_seed_clips();
    info->set_name(clip.name);
    if (clip.style >= 0 && clip.style < m.num_styles()) {
      info->set_style(m.style_names[clip.style]);
    }
    info->set_frames(static_cast<int32_t>(clip.frames.rows()));
  }
  out->set_seed_frames(m.seed_frames());
  if (include_skeleton) {
    FillSkeleton(m.skeleton, CoordinateSystem::kNative,
                 out->mutable_skeleton());
  }
  out->set_default_gibbs_iterations(m.defaults.gibbs_iterations.value());
  out->set_foot_contact_cleanup(m.foot_contact != nullptr);
  const Provenance& p = m.provenance;
  std::string line =
      absl::StrCat(ModelKindToString(m.kind), " trained ",
                   p.created_utc.empty() ? "(unknown date)" : p.created_utc,
                   " in ", static_cast<int64_t>(p.training_seconds), " s on ",
                   p.data_files.size(), " clips");
  if (!p.trainer_command.empty())
    absl::StrAppend(&line, " by `", p.trainer_command, "`");
  out->set_provenance(absl::StrReplaceAll(line, {{"\n", " "}, {"\r", " "}}));
}

void FillStyleWeights(
    const StyleModel& model, const std::vector<float>& weights,
    google::protobuf::RepeatedPtrField<v1::StyleWeight>* out) {
  out->Clear();
  for (size_t s = 0; s < weights.size() && s < model.style_names.size(); ++s) {
    if (weights[s] <= 0) continue;
    v1::StyleWeight* w = out->Add();
    w->set_style(model.style_names[s]);
    w->set_weight(weights[s]);
  }
}

void FillEvent(const SessionNotice& notice, v1::SessionEvent* out) {
  switch (notice.kind) {
    case SessionNotice::Kind::kBackpressure:
      out->set_kind(v1::SessionEvent::KIND_BACKPRESSURE);
      break;
    case SessionNotice::Kind::kStyleUpdated:
      out->set_kind(v1::SessionEvent::KIND_STYLE_UPDATED);
      break;
    case SessionNotice::Kind::kPaused:
      out->set_kind(v1::SessionEvent::KIND_PAUSED);
      break;
    case SessionNotice::Kind::kGoalAccepted:
      out->set_kind(v1::SessionEvent::KIND_GOAL_ACCEPTED);
      break;
    case SessionNotice::Kind::kGoalArrived:
      out->set_kind(v1::SessionEvent::KIND_GOAL_ARRIVED);
      break;
    case SessionNotice::Kind::kGoalRejected:
      out->set_kind(v1::SessionEvent::KIND_GOAL_REJECTED);
      break;
    case SessionNotice::Kind::kStopped:
      out->set_kind(v1::SessionEvent::KIND_STOPPED);
      break;
    case SessionNotice::Kind::kStarted:
      out->set_kind(v1::SessionEvent::KIND_STARTED);
      break;
    case SessionNotice::Kind::kCharacterRejected:
      out->set_kind(v1::SessionEvent::KIND_CHARACTER_REJECTED);
      break;
    case SessionNotice::Kind::kCharacterEnded:
      out->set_kind(v1::SessionEvent::KIND_CHARACTER_ENDED);
      break;
    case SessionNotice::Kind::kResumed:
      out->set_kind(v1::SessionEvent::KIND_RESUMED);
      break;
    case SessionNotice::Kind::kDraining:
      out->set_kind(v1::SessionEvent::KIND_DRAINING);
      break;
  }
  out->set_message(notice.message);
  out->set_frame_index(notice.frame_index);
  out->set_frames_held_back(notice.frames_held_back);
}

}  // namespace stylemotion::server
