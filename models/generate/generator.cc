#include "models/generate/generator.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <mutex>
#include <utility>

#include "absl/strings/str_cat.h"
#include "models/math/activation.h"
#include "models/math/crbm_math.h"
#include "models/model/style_spec.h"

namespace stylemotion {
namespace {

// The gates of every one-hot label depend only on the model, so generators of
// one model share one copy (L x F floats, 6.4 KB with 8 styles, would otherwise
// be most of an idle server session after its history). Computed by the same
// product as before, so results are unchanged. Entries expire with the last
// generator of their model; a generator keeps its model alive, so a live
// entry's address cannot be reused by another model.
std::shared_ptr<const Matrix> SharedStyleGates(const FcrbmWeights& top) {
  static std::mutex mu;
  static auto* cache =
      new std::map<const FcrbmWeights*, std::weak_ptr<const Matrix>>();
  std::lock_guard<std::mutex> lock(mu);
  std::weak_ptr<const Matrix>& entry = (*cache)[&top];
  if (std::shared_ptr<const Matrix> gates = entry.lock()) return gates;
  for (auto it = cache->begin(); it != cache->end();) {
    it = it->second.expired() && it->first != &top ? cache->erase(it)
                                                   : std::next(it);
  }
  auto gates =
      std::make_shared<const Matrix>(top.label_features * top.feature_factors);
  entry = gates;
  return gates;
}

absl::StatusOr<GibbsCount> ResolveGibbs(const StyleModel& model,
                                        const GeneratorOptions& o) {
  return GibbsCount::Resolve(
      o.gibbs_iterations, model.defaults.gibbs_iterations, "gibbs_iterations");
}

}  // namespace

absl::Status Validate(const StyleModel& model, const GeneratorOptions& o) {
  if (absl::Status s = ValidateStyleVector(model, o.style); !s.ok()) return s;
  if (absl::StatusOr<GibbsCount> gibbs = ResolveGibbs(model, o); !gibbs.ok()) {
    return gibbs.status();
  }
  if (!std::isfinite(o.init_noise) || o.init_noise > 10) {
    return absl::InvalidArgumentError(absl::StrCat(
        "init_noise = ", o.init_noise, "; must be finite and <= 10"));
  }
  if (o.continued_poses.rows() > 0 &&
      (o.continued_poses.cols() != model.skeleton.pose_size() ||
       !o.continued_poses.allFinite())) {
    return absl::InvalidArgumentError(
        absl::StrCat("continued_poses has ", o.continued_poses.cols(),
                     " columns; they must be finite pose rows of ",
                     model.skeleton.pose_size()));
  }
  if (o.hold_planted_feet && !o.foot_contact_cleanup) {
    return absl::InvalidArgumentError(
        "hold_planted_feet is a stage of the foot-contact cleanup; it needs "
        "foot_contact_cleanup");
  }
  if (o.foot_contact_cleanup && model.foot_contact == nullptr) {
    // The calibration is made at load from the foot bones and the seed clips.
    return absl::FailedPreconditionError(absl::StrCat(
        "foot-contact cleanup needs a calibration this model could not make: "
        "it needs CMU foot bones (",
        FootPointBoneNames()[0], ", ", FootPointBoneNames()[1], ", ",
        FootPointBoneNames()[2], " and the right-side ones) in the skeleton ('",
        model.skeleton.name,
        "') and seed clips to calibrate on (the model has ",
        model.seed_clips.size(), ")"));
  }
  const int needed = model.seed_frames();
  if (o.seed_frames.size() > 0) {
    if (o.seed_frames.cols() != model.features.num_features()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "seed frames have ", o.seed_frames.cols(),
          " features; the model uses ", model.features.num_features()));
    }
    if (o.seed_frames.rows() < needed) {
      return absl::InvalidArgumentError(
          absl::StrCat("seed has ", o.seed_frames.rows(),
                       " frames; this model needs ", needed));
    }
    if (!o.seed_frames.allFinite()) {
      return absl::InvalidArgumentError(
          "seed frames contain a non-finite value");
    }
    return absl::OkStatus();
  }
  const SeedClip* clip = model.FindSeedClip(o.seed_clip);
  if (clip == nullptr) {
    std::string names;
    for (const SeedClip& c : model.seed_clips)
      absl::StrAppend(&names, names.empty() ? "" : ", ", c.name);
    return absl::NotFoundError(
        absl::StrCat("unknown seed clip '", o.seed_clip, "'; ",
                     names.empty() ? "this model has no seed clips"
                                   : absl::StrCat("this model has: ", names)));
  }
  if (o.seed_offset < 0 || o.seed_offset > clip->frames.rows() - needed) {
    return absl::OutOfRangeError(
        absl::StrCat("seed offset ", o.seed_offset, " of clip '", clip->name,
                     "' must be in [0, ", clip->frames.rows() - needed, "]"));
  }
  return absl::OkStatus();
}

Generator::Generator(std::shared_ptr<const StyleModel> model,
                     const GeneratorOptions& options, GibbsCount gibbs)
    : model_(std::move(model)),
      options_(options),
      top_(model_->fcrbm),
      gibbs_iterations_(gibbs),
      init_noise_(options.init_noise >= 0 ? options.init_noise
                                          : model_->defaults.init_noise),
      rng_(options.rng_seed),
      root_(options.continued_poses.rows() > 0
                ? ContinuingRootState(options.continued_poses)
                : RootState{}) {
  if (options.foot_contact_cleanup) {
    FootContactOptions cleanup;
    cleanup.hold_planted_feet = options.hold_planted_feet;
    foot_cleanup_.emplace(model_->skeleton, *model_->foot_contact, cleanup);
    locomotion_.emplace(model_->fps, model_->standing_poses,
                        model_->turn_degrees_per_second);
  }
}

absl::StatusOr<std::unique_ptr<Generator>> Generator::Create(
    std::shared_ptr<const StyleModel> model, const GeneratorOptions& options) {
  if (model == nullptr) return absl::InvalidArgumentError("no model");
  if (absl::Status s = Validate(*model, options); !s.ok()) return s;
  const GibbsCount gibbs = *ResolveGibbs(*model, options);
  std::unique_ptr<Generator> generator(
      new Generator(std::move(model), options, gibbs));
  if (absl::Status s = generator->Seed(); !s.ok()) return s;
  generator->ContinuePoses();
  return generator;
}

absl::Status Generator::Seed() {
  const StyleModel& m = *model_;
  const int order = top_.order, width = top_.num_visible();
  // The gates of every one-hot label: zeta = (e_s R) C = row s of R C. A
  // fractional label's gates are the same weighted sum of these rows, so both
  // modes use them.
  style_gates_ = SharedStyleGates(top_);

  const int needed = m.seed_frames();
  Matrix window;
  if (options_.seed_frames.size() > 0) {
    window = options_.seed_frames.bottomRows(needed);
  } else {
    window = m.FindSeedClip(options_.seed_clip)
                 ->frames.middleRows(options_.seed_offset, needed);
  }
  const Matrix top_seed = m.kind == ModelKind::kHfcrbm
                              ? CrbmFilteringDistribution(m.bottom, window)
                              : window;
  history_.resize(order, width);
  for (int k = 0; k < order; ++k)
    history_.row(k) = top_seed.row(top_seed.rows() - order + k);
  history_head_ = order - 1;
  blended_ = history_.row(history_head_);

  style_in_effect_ = options_.style;
  double sum = 0;
  for (float w : style_in_effect_) sum += w;
  for (float& w : style_in_effect_) w = static_cast<float>(w / sum);
  ramp_start_ = ramp_target_ = style_in_effect_;
  body_centred_.assign(m.features.channel_count, 0.0);
  paths_dirty_ = true;
  return absl::OkStatus();
}

void Generator::ContinuePoses() {
  const MatrixD& poses = options_.continued_poses;
  if (poses.rows() == 0 || !foot_cleanup_.has_value()) return;
  // The poses were served: smoothed and kSmoothingDelayFrames behind the
  // model. With them in the smoothing window, the frame after that delay is
  // the one that follows them.
  for (int t =
           std::max<int>(0, static_cast<int>(poses.rows()) - kSmoothingTaps);
       t < poses.rows(); ++t) {
    foot_cleanup_->PrimeSmoothing(poses.row(t).data());
  }
  GeneratedFrame dropped;
  for (int i = 0; i < kSmoothingDelayFrames; ++i) Step(&dropped);
  own_chains_.reset();  // a server steps it in its batches from now on
  frame_index_ = 0;
}

absl::Status Generator::SetGoal(const LocomotionGoal& goal) {
  if (!foot_cleanup_.has_value()) {
    return absl::FailedPreconditionError(
        "a locomotion goal steers the served cleanup's heading hold; this "
        "stream has no cleanup (raw motion, or a model without feet)");
  }
  return locomotion_->SetGoal(goal, &*foot_cleanup_);
}

void Generator::SetStyle(const StyleTarget& target) {
  assert(static_cast<int>(target.weights().size()) == model_->num_styles());
  ramp_target_ = target.weights();
  ramp_start_ = style_in_effect_;
  ramp_frames_ =
      static_cast<int>(std::lround(target.transition_seconds() * model_->fps));
  ramp_done_ = 0;
  if (ramp_frames_ == 0) style_in_effect_ = ramp_target_;
  paths_dirty_ = true;
}

absl::Status Generator::SetStyle(const std::vector<float>& style,
                                 double ramp_seconds) {
  absl::StatusOr<StyleTarget> target =
      StyleTarget::Create(*model_, style, ramp_seconds);
  if (!target.ok()) return target.status();
  SetStyle(*target);
  return absl::OkStatus();
}

void Generator::AdvanceStyle() {
  if (ramp_done_ >= ramp_frames_) return;
  ++ramp_done_;
  const float t =
      static_cast<float>(ramp_done_) / static_cast<float>(ramp_frames_);
  for (size_t i = 0; i < style_in_effect_.size(); ++i) {
    style_in_effect_[i] = (1 - t) * ramp_start_[i] + t * ramp_target_[i];
  }
  if (ramp_done_ == ramp_frames_) style_in_effect_ = ramp_target_;
  paths_dirty_ = true;
}

void Generator::RebuildPaths() {
  const int styles = model_->num_styles();
  path_weights_.clear();
  path_terms_.clear();
  if (options_.mode == InterpolationMode::kStyleLabel) {
    gates_.resize(1, top_.num_factors());
    gates_.setZero();
    std::vector<std::pair<int, float>> terms;
    for (int s = 0; s < styles; ++s) {
      if (style_in_effect_[s] <= 0) continue;
      gates_ += style_in_effect_[s] * style_gates_->row(s);
      terms.emplace_back(s, style_in_effect_[s]);
    }
    path_weights_.push_back(1.0f);
    path_terms_.push_back(std::move(terms));
  } else {
    int paths = 0;
    for (int s = 0; s < styles; ++s) paths += style_in_effect_[s] > 0;
    gates_.resize(paths, top_.num_factors());
    int row = 0;
    for (int s = 0; s < styles; ++s) {
      if (style_in_effect_[s] <= 0) continue;
      gates_.row(row++) = style_gates_->row(s);
      path_weights_.push_back(style_in_effect_[s]);
      path_terms_.push_back({{s, 1.0f}});
    }
  }
  paths_dirty_ = false;
}

int Generator::PathsNextStep() const {
  if (options_.mode == InterpolationMode::kStyleLabel) return 1;
  int paths = 0;
  for (float weight : style_in_effect_) paths += weight > 0;
  return paths;
}

Generator::~Generator() = default;

ChainSlot* Generator::PrepareStep(GeneratedFrame* frame) {
  if (paths_dirty_) RebuildPaths();
  frame->index = frame_index_;
  frame->style = style_in_effect_;
  slot_.gibbs_iterations = gibbs_iterations_.value();
  slot_.mean_field = options_.mean_field;
  slot_.init_noise = init_noise_;
  slot_.rng = &rng_;
  slot_.paths = static_cast<int>(path_weights_.size());
  slot_.gates = &gates_;
  slot_.path_terms = &path_terms_;
  slot_.history = &history_;
  slot_.history_head = history_head_;
  slot_.start = &blended_;
  chain_visible_.resize(slot_.paths, top_.num_visible());
  slot_.visible = &chain_visible_;
  return &slot_;
}

void Generator::FinishStep(GeneratedFrame* frame) {
  const StyleModel& m = *model_;
  const Matrix& visible = chain_visible_;
  blended_.setZero();
  for (Eigen::Index p = 0; p < visible.rows(); ++p)
    blended_ += path_weights_[p] * visible.row(p);
  history_head_ = (history_head_ + 1) % top_.order;
  history_.row(history_head_) = blended_.row(0);

  const Matrix* features = &blended_;
  if (m.kind == ModelKind::kHfcrbm) {
    decoded_.resize(1, m.bottom.num_visible());
    decoded_.noalias() = blended_ * m.bottom.visible_hidden;
    decoded_.row(0) += m.bottom.visible_bias.transpose();
    features = &decoded_;
  }
  frame->features = features->row(0).transpose();
  DenormalizeFeatures(m.features, features->data(), body_centred_.data());
  if (locomotion_.has_value()) {
    locomotion_->BlendBodyCentred(frame->style, body_centred_.data(),
                                  &*foot_cleanup_);
  }
  frame->pose.resize(body_centred_.size());
  root_.Next(body_centred_.data(), static_cast<int>(body_centred_.size()),
             frame->pose.data());
  if (foot_cleanup_.has_value()) {
    foot_cleanup_->Apply(frame->pose.data());
    const LocomotionReport report = locomotion_->AfterFrame(&*foot_cleanup_);
    frame->locomotion = report.state;
    frame->arrived = report.arrived;
    frame->stopped = report.stopped;
    frame->started = report.started;
  }

  ++frame_index_;
  AdvanceStyle();
}

void Generator::Step(GeneratedFrame* frame) {
  if (own_chains_ == nullptr) {
    own_chains_ = std::make_unique<ChainBatch>(
        model_, /*max_sessions=*/1, /*max_rows=*/model_->num_styles());
  }
  ChainSlot* slot = PrepareStep(frame);
  own_chains_->Step(absl::MakeConstSpan(&slot, 1));
  FinishStep(frame);
}

}  // namespace stylemotion
