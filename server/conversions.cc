#include "server/conversions.h"

#include <cmath>
#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "models/preprocessing.h"
#include "models/style_spec.h"

namespace stylemotion::server {
namespace {

constexpr double kMaxTransitionSeconds = 3600;
constexpr char kEulerOrder[] = "ZXY";

// `status` with "field: " in front of its message, same code.
absl::Status InField(const std::string& field, const absl::Status& status) {
  return absl::Status(status.code(),
                      absl::StrCat(field, ": ", std::string(status.message())));
}

v1::ModelKind KindToProto(ModelKind kind) {
  return kind == ModelKind::kHfcrbm ? v1::MODEL_KIND_HFCRBM
                                    : v1::MODEL_KIND_FCRBM;
}

v1::InterpolationMode ModeToProto(InterpolationMode mode) {
  return mode == InterpolationMode::kMultiPath
             ? v1::INTERPOLATION_MODE_MULTI_PATH
             : v1::INTERPOLATION_MODE_STYLE_LABEL;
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

std::string ModeNames(const StyleModel& model) {
  std::vector<std::string> names;
  for (InterpolationMode mode : SupportedModes(model)) {
    names.push_back(v1::InterpolationMode_Name(ModeToProto(mode)));
  }
  return absl::StrJoin(names, ", ");
}

absl::StatusOr<std::vector<float>> StyleFromProto(
    const google::protobuf::RepeatedPtrField<v1::StyleWeight>& style,
    const StyleModel& model,
    const std::string& field) {
  if (style.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        field,
        " is empty; name at least one style with a weight > 0 (styles: ",
        absl::StrJoin(model.style_names, ", "),
        ")"));
  }
  std::vector<std::pair<std::string, float>> named;
  named.reserve(style.size());
  for (const v1::StyleWeight& w : style)
    named.emplace_back(w.style(), w.weight());
  absl::StatusOr<std::vector<float>> weights =
      StyleVectorFromNamedWeights(model, named);
  if (!weights.ok()) return InField(field, weights.status());
  return weights;
}

absl::StatusOr<InterpolationMode> ModeFromProto(v1::InterpolationMode mode,
                                                const HostedModel& hosted,
                                                const std::string& field) {
  InterpolationMode domain;
  switch (mode) {
    case v1::INTERPOLATION_MODE_UNSPECIFIED:
    case v1::INTERPOLATION_MODE_MULTI_PATH:
      domain = InterpolationMode::kMultiPath;
      break;
    case v1::INTERPOLATION_MODE_STYLE_LABEL:
      domain = InterpolationMode::kStyleLabel;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(field,
                       " = ",
                       static_cast<int>(mode),
                       " is not an interpolation mode model '",
                       hosted.id,
                       "' supports; it supports: ",
                       ModeNames(*hosted.model)));
  }
  for (InterpolationMode supported : SupportedModes(*hosted.model)) {
    if (supported == domain) return domain;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field,
                   " = ",
                   v1::InterpolationMode_Name(mode),
                   " is not supported by model '",
                   hosted.id,
                   "' (",
                   ModelKindToString(hosted.model->kind),
                   "); it supports: ",
                   ModeNames(*hosted.model)));
}

absl::StatusOr<CoordinateSystem> CoordinatesFromProto(
    v1::CoordinateSystem coordinates, const std::string& field) {
  switch (coordinates) {
    case v1::COORDINATE_SYSTEM_UNSPECIFIED:
    case v1::COORDINATE_SYSTEM_NATIVE:
      return CoordinateSystem::kNative;
    case v1::COORDINATE_SYSTEM_UNITY:
      return CoordinateSystem::kUnity;
    case v1::COORDINATE_SYSTEM_UNREAL:
      return CoordinateSystem::kUnreal;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          field,
          " = ",
          static_cast<int>(coordinates),
          " is not a coordinate system; use NATIVE, UNITY or UNREAL"));
  }
}

absl::Status GibbsFromProto(int32_t gibbs, const std::string& field, int* out) {
  if (gibbs < 0 || gibbs > kMaxGibbsIterations) {
    return absl::InvalidArgumentError(
        absl::StrCat(field,
                     " = ",
                     gibbs,
                     "; must be in [0, ",
                     kMaxGibbsIterations,
                     "] (0: the model's default)"));
  }
  *out = gibbs;
  return absl::OkStatus();
}

// A streaming session's chains run in every tick beside all other sessions'.
absl::Status SessionGibbsFromProto(int32_t gibbs,
                                   int max_gibbs,
                                   const std::string& field,
                                   int* out) {
  if (absl::Status s = GibbsFromProto(gibbs, field, out); !s.ok()) return s;
  if (gibbs > max_gibbs) {
    return absl::OutOfRangeError(absl::StrCat(
        field,
        " = ",
        gibbs,
        " exceeds this server's limit for streaming sessions, ",
        max_gibbs,
        " (--max_session_gibbs_iterations: every session is stepped in the "
        "same tick); use Bake for longer chains"));
  }
  return absl::OkStatus();
}

// The cleanup is on unless the request asks for raw motion or the model has no
// feet; its leg stage only on request. `prefix` names the request's fields.
absl::Status FootContactFromProto(bool raw_motion,
                                  bool hold_planted_feet,
                                  const StyleModel& model,
                                  const std::string& prefix,
                                  GeneratorOptions* options) {
  if (raw_motion && hold_planted_feet) {
    return absl::InvalidArgumentError(absl::StrCat(
        prefix,
        "hold_planted_feet is a stage of the foot-contact cleanup, which ",
        prefix,
        "raw_motion turns off; ask for one of them"));
  }
  options->foot_contact_cleanup = !raw_motion && model.foot_contact != nullptr;
  options->hold_planted_feet =
      hold_planted_feet && options->foot_contact_cleanup;
  return absl::OkStatus();
}

// Fills options->seed_clip/seed_offset or options->seed_frames. options->style
// picks the default clip.
absl::Status SeedFromProto(const v1::Seed& seed,
                           const HostedModel& hosted,
                           const std::string& field,
                           GeneratorOptions* options) {
  const StyleModel& model = *hosted.model;
  const int needed = model.seed_frames();
  if (!seed.frames().empty()) {
    const int rows = seed.frames_size();
    const int width = model.skeleton.pose_size();
    if (rows < needed) {
      return absl::InvalidArgumentError(
          absl::StrCat(field,
                       ".frames has ",
                       rows,
                       " frames; model '",
                       hosted.id,
                       "' needs at least ",
                       needed,
                       " (ModelInfo.seed_frames)"));
    }
    MatrixD poses(rows, width);
    for (int t = 0; t < rows; ++t) {
      const auto& channels = seed.frames(t).channels();
      if (channels.size() != width) {
        return absl::InvalidArgumentError(
            absl::StrCat(field,
                         ".frames[",
                         t,
                         "].channels has ",
                         channels.size(),
                         " values; model '",
                         hosted.id,
                         "' needs ",
                         width,
                         " (3 root position + 3 exp-map per joint)"));
      }
      for (int c = 0; c < width; ++c) {
        if (!std::isfinite(channels[c])) {
          return absl::InvalidArgumentError(absl::StrCat(
              field, ".frames[", t, "].channels[", c, "] is not finite"));
        }
        poses(t, c) = channels[c];
      }
    }
    Matrix features =
        NormalizeFeatures(model.features, PosesToBodyCentred(poses));
    if (!features.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".frames give non-finite model features; send real motion"));
    }
    options->seed_frames = std::move(features);
    return absl::OkStatus();
  }
  const SeedClip* clip = nullptr;
  if (seed.clip().empty()) {
    if (model.seed_clips.empty()) {
      return absl::NotFoundError(absl::StrCat("model '",
                                              hosted.id,
                                              "' has no seed clips; send ",
                                              field,
                                              ".frames"));
    }
    clip = model.DefaultSeedClip(options->style);
  } else {
    clip = model.FindSeedClip(seed.clip());
    if (clip == nullptr) {
      std::vector<std::string> names;
      for (const SeedClip& c : model.seed_clips) names.push_back(c.name);
      return absl::NotFoundError(absl::StrCat(field,
                                              ".clip = '",
                                              seed.clip(),
                                              "' is not a seed clip of model '",
                                              hosted.id,
                                              "'; it has: ",
                                              absl::StrJoin(names, ", ")));
    }
  }
  const int64_t last = static_cast<int64_t>(clip->frames.rows()) - needed;
  if (seed.offset() < 0 || seed.offset() > last) {
    return absl::OutOfRangeError(absl::StrCat(field,
                                              ".offset = ",
                                              seed.offset(),
                                              " is out of range for clip '",
                                              clip->name,
                                              "'; must be in [0, ",
                                              last,
                                              "]"));
  }
  options->seed_clip = clip->name;
  options->seed_offset = seed.offset();
  return absl::OkStatus();
}

absl::Status TransitionFromProto(float seconds,
                                 const std::string& field,
                                 double* out) {
  if (!std::isfinite(seconds) || seconds < 0 ||
      seconds > kMaxTransitionSeconds) {
    return absl::InvalidArgumentError(
        absl::StrCat(field,
                     " = ",
                     seconds,
                     "; must be finite and in [0, ",
                     kMaxTransitionSeconds,
                     "]"));
  }
  *out = seconds;
  return absl::OkStatus();
}

}  // namespace

std::string BoundedMessage(absl::string_view message) {
  constexpr size_t kMaxBytes = 1024;
  if (message.size() <= kMaxBytes) return std::string(message);
  return absl::StrCat(message.substr(0, kMaxBytes),
                      "... (",
                      message.size() - kMaxBytes,
                      " more bytes)");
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
  // The generator runs both modes for both kinds (models/generator.h).
  return {InterpolationMode::kStyleLabel, InterpolationMode::kMultiPath};
}

void FillSkeleton(const mocap::Skeleton& skeleton,
                  CoordinateSystem coordinates,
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

void FillModelInfo(const HostedModel& hosted,
                   bool include_skeleton,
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
    FillSkeleton(
        m.skeleton, CoordinateSystem::kNative, out->mutable_skeleton());
  }
  out->set_default_gibbs_iterations(m.defaults.gibbs_iterations);
  out->set_foot_contact_cleanup(m.foot_contact != nullptr);
  const Provenance& p = m.provenance;
  std::string line =
      absl::StrCat(ModelKindToString(m.kind),
                   " trained ",
                   p.created_utc.empty() ? "(unknown date)" : p.created_utc,
                   " in ",
                   static_cast<int64_t>(p.training_seconds),
                   " s on ",
                   p.data_files.size(),
                   " clips");
  if (!p.trainer_command.empty())
    absl::StrAppend(&line, " by `", p.trainer_command, "`");
  out->set_provenance(absl::StrReplaceAll(line, {{"\n", " "}, {"\r", " "}}));
}

absl::StatusOr<SessionConfig> SessionConfigFromProto(
    const v1::OpenSession& open,
    const ModelRegistry& registry,
    int max_gibbs_iterations) {
  absl::StatusOr<const HostedModel*> found =
      registry.Lookup(open.model_id(), "open.model_id");
  if (!found.ok()) return found.status();
  const HostedModel* hosted = *found;
  const StyleModel& model = *hosted->model;
  SessionConfig config;
  config.model_id = hosted->id;
  config.model = hosted->model;
  absl::StatusOr<std::vector<float>> style =
      StyleFromProto(open.style(), model, "open.style");
  if (!style.ok()) return style.status();
  config.generator.style = *std::move(style);
  absl::StatusOr<InterpolationMode> mode =
      ModeFromProto(open.mode(), *hosted, "open.mode");
  if (!mode.ok()) return mode.status();
  config.generator.mode = *mode;
  switch (open.pacing()) {
    case v1::PACING_UNSPECIFIED:
    case v1::PACING_REAL_TIME:
      config.pacing = Pacing::kRealTime;
      break;
    case v1::PACING_AS_FAST_AS_READ:
      config.pacing = Pacing::kAsFastAsRead;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("open.pacing = ",
                       static_cast<int>(open.pacing()),
                       " is not a pacing; use REAL_TIME or AS_FAST_AS_READ"));
  }
  absl::StatusOr<CoordinateSystem> coordinates =
      CoordinatesFromProto(open.coordinates(), "open.coordinates");
  if (!coordinates.ok()) return coordinates.status();
  config.frame.coordinates = *coordinates;
  config.frame.include_exp_map = open.include_exp_map();
  config.frame.include_world_positions = open.include_world_positions();
  if (absl::Status s =
          SessionGibbsFromProto(open.gibbs_iterations(),
                                max_gibbs_iterations,
                                "open.gibbs_iterations",
                                &config.generator.gibbs_iterations);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          SeedFromProto(open.seed(), *hosted, "open.seed", &config.generator);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = FootContactFromProto(open.raw_motion(),
                                            open.hold_planted_feet(),
                                            model,
                                            "open.",
                                            &config.generator);
      !s.ok()) {
    return s;
  }
  config.frame_limit = open.frame_limit();
  config.rng_seed_given = open.has_rng_seed();
  if (config.rng_seed_given)
    config.generator.rng_seed = open.rng_seed().value();
  if (absl::Status s = Validate(model, config.generator); !s.ok()) {
    return InField("open", s);
  }
  return config;
}

absl::StatusOr<StyleChange> StyleChangeFromProto(const v1::StyleUpdate& update,
                                                 const StyleModel& model) {
  StyleChange change;
  absl::StatusOr<std::vector<float>> weights =
      StyleFromProto(update.style(), model, "style.style");
  if (!weights.ok()) return weights.status();
  change.weights = *std::move(weights);
  if (absl::Status s = TransitionFromProto(update.transition_seconds(),
                                           "style.transition_seconds",
                                           &change.transition_seconds);
      !s.ok()) {
    return s;
  }
  return change;
}

absl::StatusOr<ControlAction> ControlActionFromProto(
    const v1::Control& control) {
  switch (control.action()) {
    case v1::Control::ACTION_PAUSE:
      return ControlAction::kPause;
    case v1::Control::ACTION_RESUME:
      return ControlAction::kResume;
    case v1::Control::ACTION_CLOSE:
      return ControlAction::kClose;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("control.action = ",
                       static_cast<int>(control.action()),
                       "; use ACTION_PAUSE, ACTION_RESUME or ACTION_CLOSE"));
  }
}

absl::StatusOr<BakeSpec> BakeSpecFromProto(const v1::BakeRequest& request,
                                           const ModelRegistry& registry,
                                           int64_t max_frames) {
  absl::StatusOr<const HostedModel*> found =
      registry.Lookup(request.model_id(), "model_id");
  if (!found.ok()) return found.status();
  const HostedModel* hosted = *found;
  const StyleModel& model = *hosted->model;
  BakeSpec spec;
  spec.model_id = hosted->id;
  spec.model = hosted->model;
  absl::StatusOr<InterpolationMode> mode =
      ModeFromProto(request.mode(), *hosted, "mode");
  if (!mode.ok()) return mode.status();
  spec.generator.mode = *mode;
  if (request.schedule().empty()) {
    return absl::InvalidArgumentError(
        "schedule is empty; give at least one StyleKey at time_seconds 0");
  }
  double previous_time = -1;
  for (int k = 0; k < request.schedule_size(); ++k) {
    const v1::StyleKey& key = request.schedule(k);
    const std::string field = absl::StrCat("schedule[", k, "]");
    const double time = key.time_seconds();
    if (!std::isfinite(time) || time < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".time_seconds = ", time, "; must be finite and >= 0"));
    }
    if (k == 0 && time != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".time_seconds = ", time, "; the first key must be at 0"));
    }
    if (k > 0 && !(time > previous_time)) {
      return absl::InvalidArgumentError(
          absl::StrCat(field,
                       ".time_seconds = ",
                       time,
                       "; keys must be in increasing time order (previous ",
                       previous_time,
                       ")"));
    }
    previous_time = time;
    BakeKey bake_key;
    // Clamped before the cast: a key beyond any clip (1e18 s) never fires.
    bake_key.frame = static_cast<int64_t>(
        std::ceil(std::min(time * model.fps, 1e15) - 1e-6));
    absl::StatusOr<std::vector<float>> weights =
        StyleFromProto(key.style(), model, absl::StrCat(field, ".style"));
    if (!weights.ok()) return weights.status();
    bake_key.change.weights = *std::move(weights);
    if (absl::Status s =
            TransitionFromProto(key.transition_seconds(),
                                absl::StrCat(field, ".transition_seconds"),
                                &bake_key.change.transition_seconds);
        !s.ok()) {
      return s;
    }
    spec.keys.push_back(std::move(bake_key));
  }
  spec.generator.style = spec.keys.front().change.weights;
  const double duration = request.duration_seconds();
  const double max_seconds = static_cast<double>(max_frames) / model.fps;
  if (!std::isfinite(duration) || duration <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "duration_seconds = ", duration, "; must be finite and > 0"));
  }
  if (duration > max_seconds) {
    return absl::OutOfRangeError(
        absl::StrCat("duration_seconds = ",
                     duration,
                     " exceeds the server's maximum of ",
                     max_seconds,
                     " s (--max_frames_per_session)"));
  }
  spec.frames = std::max<int64_t>(1, std::llround(duration * model.fps));
  absl::StatusOr<CoordinateSystem> coordinates =
      CoordinatesFromProto(request.coordinates(), "coordinates");
  if (!coordinates.ok()) return coordinates.status();
  spec.frame.coordinates = *coordinates;
  spec.frame.include_exp_map = request.include_exp_map();
  spec.frame.include_world_positions = request.include_world_positions();
  if (absl::Status s = GibbsFromProto(request.gibbs_iterations(),
                                      "gibbs_iterations",
                                      &spec.generator.gibbs_iterations);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          SeedFromProto(request.seed(), *hosted, "seed", &spec.generator);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = FootContactFromProto(request.raw_motion(),
                                            request.hold_planted_feet(),
                                            model,
                                            "",
                                            &spec.generator);
      !s.ok()) {
    return s;
  }
  spec.rng_seed_given = request.has_rng_seed();
  if (spec.rng_seed_given) spec.generator.rng_seed = request.rng_seed().value();
  if (absl::Status s = Validate(model, spec.generator); !s.ok()) {
    return InField("BakeRequest", s);
  }
  return spec;
}

void FillStyleWeights(
    const StyleModel& model,
    const std::vector<float>& weights,
    google::protobuf::RepeatedPtrField<v1::StyleWeight>* out) {
  out->Clear();
  for (size_t s = 0; s < weights.size() && s < model.style_names.size(); ++s) {
    if (weights[s] <= 0) continue;
    v1::StyleWeight* w = out->Add();
    w->set_style(model.style_names[s]);
    w->set_weight(weights[s]);
  }
}

void FillFrame(const StyleModel& model,
               const GeneratedFrame& frame,
               const FrameOptions& options,
               v1::Frame* out) {
  const mocap::Skeleton& skeleton = model.skeleton;
  const CoordinateTransform t = TransformFor(options.coordinates);
  const double* pose = frame.pose.data();
  out->set_index(static_cast<uint64_t>(frame.index));
  out->set_time_seconds(static_cast<double>(frame.index) / model.fps);
  FillStyleWeights(model, frame.style, out->mutable_style());
  SetVec3(ConvertPosition(t, Vec3(pose[0], pose[1], pose[2])),
          out->mutable_root_position());
  out->clear_joint_rotations();
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    const Quat q = RotationToQuat(
        ConvertRotation(t, mocap::LocalRotation(skeleton, b, pose)));
    SetQuat(q, out->add_joint_rotations());
    if (b == 0) SetQuat(q, out->mutable_root_rotation());
  }
  out->clear_exp_map();
  if (options.include_exp_map) {
    out->mutable_exp_map()->Reserve(static_cast<int>(frame.pose.size()));
    for (double v : frame.pose) out->add_exp_map(static_cast<float>(v));
  }
  out->clear_world_positions();
  if (options.include_world_positions) {
    for (const Vec3& p : mocap::JointWorldPositions(skeleton, pose)) {
      SetVec3(ConvertPosition(t, p), out->add_world_positions());
    }
  }
  out->set_lateness_seconds(0);
}

void FillStarted(const std::string& session_id,
                 const SessionConfig& config,
                 uint64_t frame_limit,
                 uint64_t rng_seed,
                 v1::SessionStarted* out) {
  const StyleModel& m = *config.model;
  out->set_session_id(session_id);
  out->set_model_id(config.model_id);
  out->set_kind(KindToProto(m.kind));
  out->set_mode(ModeToProto(config.generator.mode));
  out->set_fps(m.fps);
  out->set_frame_limit(frame_limit);
  out->set_rng_seed(rng_seed);
  FillSkeleton(m.skeleton, config.frame.coordinates, out->mutable_skeleton());
  out->set_foot_contact_cleanup(config.generator.foot_contact_cleanup);
  out->set_hold_planted_feet(config.generator.hold_planted_feet);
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
    case SessionNotice::Kind::kResumed:
      out->set_kind(v1::SessionEvent::KIND_RESUMED);
      break;
  }
  out->set_message(notice.message);
  out->set_frame_index(notice.frame_index);
  out->set_frames_held_back(notice.frames_held_back);
}

}  // namespace stylemotion::server
