#include "server/requests.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/status_macros.h"
#include "models/model/style_spec.h"
#include "models/motion/preprocessing.h"
#include "server/conversions.h"

namespace stylemotion::server {
namespace {

constexpr double kMaxTransitionSeconds = 3600;

// `status` with "field: " in front of its message, same code.
absl::Status InField(const std::string& field, const absl::Status& status) {
  return absl::Status(status.code(),
                      absl::StrCat(field, ": ", std::string(status.message())));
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
    const StyleModel& model, const std::string& field) {
  if (style.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " is empty; name at least one style with a weight > 0 (styles: ",
        absl::StrJoin(model.style_names, ", "), ")"));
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
          absl::StrCat(field, " = ", static_cast<int>(mode),
                       " is not an interpolation mode model '", hosted.id,
                       "' supports; it supports: ", ModeNames(*hosted.model)));
  }
  for (InterpolationMode supported : SupportedModes(*hosted.model)) {
    if (supported == domain) return domain;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field, " = ", v1::InterpolationMode_Name(mode),
                   " is not supported by model '", hosted.id, "' (",
                   ModelKindToString(hosted.model->kind),
                   "); it supports: ", ModeNames(*hosted.model)));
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
          field, " = ", static_cast<int>(coordinates),
          " is not a coordinate system; use NATIVE, UNITY or UNREAL"));
  }
}

// Writes the resolved count (0: the model's default) into `out`.
absl::Status GibbsFromProto(int32_t gibbs, const StyleModel& model,
                            const std::string& field, int* out) {
  absl::StatusOr<GibbsCount> count =
      GibbsCount::Resolve(gibbs, model.defaults.gibbs_iterations, field);
  if (!count.ok()) return count.status();
  *out = count->value();
  return absl::OkStatus();
}

absl::Status OverSessionLimit(const std::string& field,
                              const std::string& asked, int max_gibbs) {
  return absl::OutOfRangeError(absl::StrCat(
      field, " = ", asked,
      " exceeds this server's limit for streaming sessions, ", max_gibbs,
      " (--max_session_gibbs_iterations: every session is stepped in the "
      "same tick); use Bake for longer chains"));
}

// A streaming session's chains run in every tick beside all other sessions',
// so the resolved count, the model's default included, must be within the
// server's session limit.
absl::Status SessionGibbsFromProto(int32_t gibbs, const StyleModel& model,
                                   int max_gibbs, const std::string& field,
                                   int* out) {
  // The session limit first: above it, even a value Bake would take is out of
  // range here, and the message should quote the limit that applies.
  if (gibbs > max_gibbs) {
    return OverSessionLimit(field, absl::StrCat(gibbs), max_gibbs);
  }
  RETURN_IF_ERROR(GibbsFromProto(gibbs, model, field, out));
  if (*out > max_gibbs) {
    return OverSessionLimit(
        field, absl::StrCat("0 (the model's default, ", *out, ")"), max_gibbs);
  }
  return absl::OkStatus();
}

// The cleanup is on unless the request asks for raw motion or the model has no
// feet; its leg stage only on request. `prefix` names the request's fields.
absl::Status FootContactFromProto(bool raw_motion, bool hold_planted_feet,
                                  const StyleModel& model,
                                  const std::string& prefix,
                                  GeneratorOptions* options) {
  if (raw_motion && hold_planted_feet) {
    return absl::InvalidArgumentError(absl::StrCat(
        prefix,
        "hold_planted_feet is a stage of the foot-contact cleanup, which ",
        prefix, "raw_motion turns off; ask for one of them"));
  }
  options->foot_contact_cleanup = !raw_motion && model.foot_contact != nullptr;
  options->hold_planted_feet =
      hold_planted_feet && options->foot_contact_cleanup;
  return absl::OkStatus();
}

// Fills options->seed_clip/seed_offset or options->seed_frames. options->style
// picks the default clip.
absl::Status SeedFromProto(const v1::Seed& seed, const HostedModel& hosted,
                           const std::string& field,
                           GeneratorOptions* options) {
  const StyleModel& model = *hosted.model;
  const int needed = model.seed_frames();
  if (!seed.frames().empty()) {
    const int rows = seed.frames_size();
    const int width = model.skeleton.pose_size();
    if (rows < needed) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".frames has ", rows, " frames; model '", hosted.id,
          "' needs at least ", needed, " (ModelInfo.seed_frames)"));
    }
    MatrixD poses(rows, width);
    for (int t = 0; t < rows; ++t) {
      const auto& channels = seed.frames(t).channels();
      if (channels.size() != width) {
        return absl::InvalidArgumentError(absl::StrCat(
            field, ".frames[", t, "].channels has ", channels.size(),
            " values; model '", hosted.id, "' needs ", width,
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
    if (seed.continue_frames()) options->continued_poses = std::move(poses);
    return absl::OkStatus();
  }
  if (seed.continue_frames()) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".continue_frames goes on from ", field,
        ".frames, which are not set; send the frames to continue"));
  }
  const SeedClip* clip = nullptr;
  if (seed.clip().empty()) {
    if (model.seed_clips.empty()) {
      return absl::NotFoundError(absl::StrCat("model '", hosted.id,
                                              "' has no seed clips; send ",
                                              field, ".frames"));
    }
    clip = model.DefaultSeedClip(options->style);
  } else {
    clip = model.FindSeedClip(seed.clip());
    if (clip == nullptr) {
      std::vector<std::string> names;
      for (const SeedClip& c : model.seed_clips) names.push_back(c.name);
      return absl::NotFoundError(absl::StrCat(
          field, ".clip = '", seed.clip(), "' is not a seed clip of model '",
          hosted.id, "'; it has: ", absl::StrJoin(names, ", ")));
    }
  }
  const int64_t last = static_cast<int64_t>(clip->frames.rows()) - needed;
  if (seed.offset() < 0 || seed.offset() > last) {
    return absl::OutOfRangeError(absl::StrCat(
        field, ".offset = ", seed.offset(), " is out of range for clip '",
        clip->name, "'; must be in [0, ", last, "]"));
  }
  options->seed_clip = clip->name;
  options->seed_offset = seed.offset();
  return absl::OkStatus();
}

absl::Status TransitionFromProto(float seconds, const std::string& field,
                                 double* out) {
  if (!std::isfinite(seconds) || seconds < 0 ||
      seconds > kMaxTransitionSeconds) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = ", seconds, "; must be finite and in [0, ",
                     kMaxTransitionSeconds, "]"));
  }
  *out = seconds;
  return absl::OkStatus();
}

// A style change's weights (`<field>.style`) and transition
// (`<field>.transition_seconds`), each error naming its field.
template <typename Weights>
absl::StatusOr<StyleTarget> StyleTargetFromProto(const Weights& style,
                                                 float transition_seconds,
                                                 const StyleModel& model,
                                                 const std::string& field) {
  absl::StatusOr<std::vector<float>> weights =
      StyleFromProto(style, model, absl::StrCat(field, ".style"));
  if (!weights.ok()) return weights.status();
  double transition = 0;
  RETURN_IF_ERROR(TransitionFromProto(
      transition_seconds, absl::StrCat(field, ".transition_seconds"),
      &transition));
  return StyleTarget::Create(model, *weights, transition);
}

// The fields OpenSession and BakeRequest share, read the same way for both:
// mode, coordinates, output options, seed, cleanup, RNG seed. `prefix` names
// the request's fields ("open." or ""); Gibbs and style differ and are read by
// the callers.
absl::Status RigFromProto(v1::Rig rig, bool include_exp_map,
                          const StyleModel& model, const std::string& field,
                          FrameOptions* out) {
  if (rig == v1::RIG_MODEL) return absl::OkStatus();
  if (rig != v1::RIG_HUMANOID) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = ", static_cast<int>(rig), " is not a Rig"));
  }
  if (model.humanoid_rig == nullptr) {
    return absl::FailedPreconditionError(absl::StrCat(
        field, " = RIG_HUMANOID: this model's skeleton ('", model.skeleton.name,
        "') has not the CMU joints the rig maps"));
  }
  if (include_exp_map) {
    return absl::InvalidArgumentError(absl::StrCat(
        field,
        " = RIG_HUMANOID with include_exp_map: the exp-maps are the "
        "model's channels, which the rig does not have"));
  }
  out->humanoid_rig = true;
  return absl::OkStatus();
}

template <typename Request, typename Spec>
absl::Status SharedFieldsFromProto(const Request& request,
                                   const HostedModel& hosted,
                                   const std::string& prefix, Spec* spec) {
  absl::StatusOr<InterpolationMode> mode =
      ModeFromProto(request.mode(), hosted, absl::StrCat(prefix, "mode"));
  if (!mode.ok()) return mode.status();
  spec->generator.mode = *mode;
  absl::StatusOr<CoordinateSystem> coordinates = CoordinatesFromProto(
      request.coordinates(), absl::StrCat(prefix, "coordinates"));
  if (!coordinates.ok()) return coordinates.status();
  spec->frame.coordinates = *coordinates;
  spec->frame.include_exp_map = request.include_exp_map();
  spec->frame.include_world_positions = request.include_world_positions();
  RETURN_IF_ERROR(RigFromProto(request.rig(), request.include_exp_map(),
                               *hosted.model, absl::StrCat(prefix, "rig"),
                               &spec->frame));
  RETURN_IF_ERROR(SeedFromProto(
      request.seed(), hosted, absl::StrCat(prefix, "seed"), &spec->generator));
  RETURN_IF_ERROR(
      FootContactFromProto(request.raw_motion(), request.hold_planted_feet(),
                           *hosted.model, prefix, &spec->generator));
  spec->frame.report_locomotion = spec->generator.foot_contact_cleanup;
  spec->rng_seed_given = request.has_rng_seed();
  if (spec->rng_seed_given) {
    spec->generator.rng_seed = request.rng_seed().value();
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<SessionConfig> SessionConfigFromProto(
    const v1::OpenSession& open, const ModelRegistry& registry,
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
          absl::StrCat("open.pacing = ", static_cast<int>(open.pacing()),
                       " is not a pacing; use REAL_TIME or AS_FAST_AS_READ"));
  }
  RETURN_IF_ERROR(SharedFieldsFromProto(open, *hosted, "open.", &config));
  RETURN_IF_ERROR(SessionGibbsFromProto(
      open.gibbs_iterations(), model, max_gibbs_iterations,
      "open.gibbs_iterations", &config.generator.gibbs_iterations));
  config.frame_limit = open.frame_limit();
  if (open.has_goal()) {
    absl::StatusOr<LocomotionGoal> goal = GoalFromProto(
        open.goal(), config.frame.coordinates,
        GoalAbility::Of(model, config.generator.foot_contact_cleanup),
        "open.goal");
    if (!goal.ok()) return goal.status();
    config.goal = *goal;
  }
  if (absl::Status s = Validate(model, config.generator); !s.ok()) {
    return InField("open", s);
  }
  return config;
}

absl::StatusOr<StyleChange> StyleChangeFromProto(const v1::StyleUpdate& update,
                                                 const StyleModel& model) {
  absl::StatusOr<StyleTarget> target = StyleTargetFromProto(
      update.style(), update.transition_seconds(), model, "style");
  if (!target.ok()) return target.status();
  return StyleChange{*std::move(target), std::nullopt, update.at_frame()};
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
          absl::StrCat("control.action = ", static_cast<int>(control.action()),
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
          absl::StrCat(field, ".time_seconds = ", time,
                       "; keys must be in increasing time order (previous ",
                       previous_time, ")"));
    }
    previous_time = time;
    // Clamped before the cast: a key beyond any clip (1e18 s) never fires.
    const int64_t frame = static_cast<int64_t>(
        std::ceil(std::min(time * model.fps, 1e15) - 1e-6));
    absl::StatusOr<StyleTarget> target = StyleTargetFromProto(
        key.style(), key.transition_seconds(), model, field);
    if (!target.ok()) return target.status();
    spec.keys.push_back(
        BakeKey{frame, StyleChange{*std::move(target), std::nullopt, 0}});
  }
  spec.generator.style = spec.keys.front().change.target.weights();
  const double duration = request.duration_seconds();
  const double max_seconds = static_cast<double>(max_frames) / model.fps;
  if (!std::isfinite(duration) || duration <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "duration_seconds = ", duration, "; must be finite and > 0"));
  }
  if (duration > max_seconds) {
    return absl::OutOfRangeError(absl::StrCat(
        "duration_seconds = ", duration, " exceeds the server's maximum of ",
        max_seconds, " s (--max_frames_per_session)"));
  }
  spec.frames = std::max<int64_t>(1, std::llround(duration * model.fps));
  RETURN_IF_ERROR(SharedFieldsFromProto(request, *hosted, "", &spec));
  RETURN_IF_ERROR(GibbsFromProto(request.gibbs_iterations(), model,
                                 "gibbs_iterations",
                                 &spec.generator.gibbs_iterations));
  RETURN_IF_ERROR(BakeGoalsFromProto(
      request, spec.frame.coordinates,
      GoalAbility::Of(model, spec.generator.foot_contact_cleanup), model.fps,
      &spec.goals));
  if (absl::Status s = Validate(model, spec.generator); !s.ok()) {
    return InField("BakeRequest", s);
  }
  return spec;
}

}  // namespace stylemotion::server
