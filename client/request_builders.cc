// Options to protocol requests: the checks of LiveSession::Options and
// BakeOptions and the OpenSession and BakeRequest messages they become
// (declared in client.h).
#include <string>

#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "common/config_error.h"
#include "common/status_macros.h"

namespace stylemotion::client {
namespace {

// Both sessions' and bakes' gibbs_iterations; `options` names the struct.
absl::Status ValidateGibbsIterations(absl::string_view options,
                                     int gibbs_iterations) {
  if (gibbs_iterations >= 0) return absl::OkStatus();
  return ConfigurationError(absl::StrCat(options, "::gibbs_iterations"),
                            absl::StrCat(gibbs_iterations),
                            ">= 0 (0: the model's default)");
}

// A value as an error shows it: "" when empty.
std::string ValueOrEmptyQuotes(const std::string& text) {
  return text.empty() ? "\"\"" : text;
}

}  // namespace

void AddStyleWeights(const StyleWeights& weights,
                     google::protobuf::RepeatedPtrField<v1::StyleWeight>* out) {
  for (const auto& [name, weight] : weights) {
    v1::StyleWeight* w = out->Add();
    w->set_style(name);
    w->set_weight(weight);
  }
}

absl::Status Validate(const LiveSession::Options& options) {
  if (options.model_id.empty()) {
    return ConfigurationError("LiveSession::Options::model_id", "\"\"",
                              "not empty");
  }
  absl::Status style = ValidateStyleWeights(options.style);
  if (!style.ok()) {
    return ConfigurationError(
        "LiveSession::Options::style",
        ValueOrEmptyQuotes(FormatStyleWeights(options.style)),
        absl::StrCat("valid style weights (", style.message(), ")"));
  }
  if (!v1::InterpolationMode_IsValid(options.mode)) {
    return ConfigurationError("LiveSession::Options::mode",
                              absl::StrCat(static_cast<int>(options.mode)),
                              "an InterpolationMode");
  }
  if (!v1::Pacing_IsValid(options.pacing)) {
    return ConfigurationError("LiveSession::Options::pacing",
                              absl::StrCat(static_cast<int>(options.pacing)),
                              "a Pacing");
  }
  if (!v1::CoordinateSystem_IsValid(options.coordinates)) {
    return ConfigurationError(
        "LiveSession::Options::coordinates",
        absl::StrCat(static_cast<int>(options.coordinates)),
        "a CoordinateSystem");
  }
  if (options.seed_offset < 0) {
    return ConfigurationError("LiveSession::Options::seed_offset",
                              absl::StrCat(options.seed_offset), ">= 0");
  }
  if (options.raw_motion && options.hold_planted_feet) {
    return ConfigurationError(
        "LiveSession::Options::hold_planted_feet", "true",
        "false with raw_motion (a stage of the foot-contact cleanup, which "
        "raw_motion turns off)");
  }
  RETURN_IF_ERROR(ValidateGibbsIterations("LiveSession::Options",
                                          options.gibbs_iterations));
  if (options.max_queued_frames < 1) {
    return ConfigurationError("LiveSession::Options::max_queued_frames",
                              absl::StrCat(options.max_queued_frames), ">= 1");
  }
  if (options.deadline <= absl::ZeroDuration()) {
    return ConfigurationError("LiveSession::Options::deadline",
                              absl::FormatDuration(options.deadline), "> 0");
  }
  return absl::OkStatus();
}

v1::SessionRequest ToOpenRequest(const LiveSession::Options& options) {
  v1::SessionRequest request;
  v1::OpenSession* open = request.mutable_open();
  open->set_model_id(options.model_id);
  AddStyleWeights(options.style, open->mutable_style());
  open->set_mode(options.mode);
  v1::Seed* seed = open->mutable_seed();
  seed->set_clip(options.seed_clip);
  seed->set_offset(options.seed_offset);
  for (const v1::PoseFrame& frame : options.seed_frames) {
    *seed->add_frames() = frame;
  }
  seed->set_continue_frames(options.continue_seed_frames);
  open->set_pacing(options.pacing);
  open->set_frame_limit(options.frame_limit);
  if (options.rng_seed.has_value()) {
    open->mutable_rng_seed()->set_value(*options.rng_seed);
  }
  open->set_coordinates(options.coordinates);
  open->set_include_exp_map(options.include_exp_map);
  open->set_include_world_positions(options.include_world_positions);
  open->set_gibbs_iterations(options.gibbs_iterations);
  open->set_raw_motion(options.raw_motion);
  open->set_hold_planted_feet(options.hold_planted_feet);
  open->set_rig(options.rig);
  if (options.goal.has_value()) *open->mutable_goal() = *options.goal;
  return request;
}

absl::Status Validate(const BakeOptions& options) {
  if (options.model_id.empty()) {
    return ConfigurationError("BakeOptions::model_id", "\"\"", "not empty");
  }
  absl::Status schedule = ValidateStyleSchedule(options.schedule);
  if (!schedule.ok()) {
    return ConfigurationError(
        "BakeOptions::schedule",
        ValueOrEmptyQuotes(FormatStyleSchedule(options.schedule)),
        absl::StrCat("a valid style schedule (", schedule.message(), ")"));
  }
  if (options.duration <= absl::ZeroDuration() ||
      options.duration == absl::InfiniteDuration()) {
    return ConfigurationError("BakeOptions::duration",
                              absl::FormatDuration(options.duration),
                              "finite and > 0");
  }
  if (options.seed_offset < 0) {
    return ConfigurationError("BakeOptions::seed_offset",
                              absl::StrCat(options.seed_offset), ">= 0");
  }
  RETURN_IF_ERROR(
      ValidateGibbsIterations("BakeOptions", options.gibbs_iterations));
  if (options.raw_motion && options.hold_planted_feet) {
    return ConfigurationError(
        "BakeOptions::hold_planted_feet", "true",
        "false with raw_motion (a stage of the foot-contact cleanup, which "
        "raw_motion turns off)");
  }
  return absl::OkStatus();
}

v1::BakeRequest ToBakeRequest(const BakeOptions& options) {
  v1::BakeRequest request;
  request.set_model_id(options.model_id);
  request.set_mode(options.mode);
  for (const StyleKeyframe& key : options.schedule) {
    v1::StyleKey* k = request.add_schedule();
    k->set_time_seconds(absl::ToDoubleSeconds(key.at));
    AddStyleWeights(key.weights, k->mutable_style());
    k->set_transition_seconds(
        static_cast<float>(absl::ToDoubleSeconds(key.transition)));
  }
  request.set_duration_seconds(absl::ToDoubleSeconds(options.duration));
  request.mutable_seed()->set_clip(options.seed_clip);
  request.mutable_seed()->set_offset(options.seed_offset);
  if (options.rng_seed.has_value()) {
    request.mutable_rng_seed()->set_value(*options.rng_seed);
  }
  request.set_coordinates(options.coordinates);
  request.set_include_exp_map(options.include_exp_map);
  request.set_include_world_positions(options.include_world_positions);
  request.set_gibbs_iterations(options.gibbs_iterations);
  request.set_raw_motion(options.raw_motion);
  request.set_hold_planted_feet(options.hold_planted_feet);
  request.set_rig(options.rig);
  for (const auto& [at, goal] : options.goals) {
    v1::GoalKey* key = request.add_goals();
    key->set_time_seconds(absl::ToDoubleSeconds(at));
    *key->mutable_goal() = goal;
  }
  return request;
}

}  // namespace stylemotion::client
