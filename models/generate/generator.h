// A stateful per-session motion generator (docs/design/models.md section 4). It
// owns a fixed history window, the style in effect and an RNG; memory does not
// grow with stream length. No clocks and no I/O: the caller decides when to
// Step().
//
// Four modes: {FCRBM, HFCRBM} x {style-label, multi-path}. Multi-path runs one
// path per style with weight > 0, each with its one-hot label, and blends their
// outputs by weight: at the visible layer for the FCRBM, at the hidden layer
// (the top layer's visibles) for the HFCRBM, whose blend is decoded by the
// reduced CRBM. The blend is the shared history every path sees on the next
// step.
#ifndef STYLEMOTION_MODELS_GENERATE_GENERATOR_H_
#define STYLEMOTION_MODELS_GENERATE_GENERATOR_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/generate/chain_batch.h"
#include "models/generate/locomotion_control.h"
#include "models/math/eigen_types.h"
#include "models/math/rng.h"
#include "models/model/model.h"
#include "models/model/style_spec.h"
#include "models/motion/foot_contact.h"
#include "models/motion/preprocessing.h"

namespace stylemotion {

struct GeneratorOptions {
  InterpolationMode mode = InterpolationMode::kMultiPath;
  std::vector<float> style;  // one weight per model style, >= 0, sum > 0
  // Seed: `seed_frames` if non-empty (normalised features, at least
  // StyleModel::seed_frames() rows, the last ones are used), else the named
  // seed clip starting at `seed_offset`.
  std::string seed_clip;
  int seed_offset = 0;
  Matrix seed_frames;
  // A resumed stream: the native pose rows it goes on from (the last frames
  // a client received; empty: none). Its root starts where they end instead
  // of at the origin, and the served cleanup's smoothing goes on from them
  // (kSmoothingDelayFrames frames are generated and dropped at creation), so
  // the first frame follows the last of them as the next frame would have.
  MatrixD continued_poses;
  int gibbs_iterations = 0;  // 0: the model's default
  bool mean_field = false;   // use probabilities instead of sampled hiddens
  float init_noise = -1;     // < 0: the model's default
  uint64_t rng_seed = 1;
  // The served cleanup (foot_contact.h) of the emitted poses: heading held,
  // the root's ground motion re-derived from the planted feet, on average no
  // slower than 0.9 of the model's pace, the pose smoothed over 7 frames;
  // features and the model's history are not affected. Needs
  // StyleModel::foot_contact.
  bool foot_contact_cleanup = false;
  // With the cleanup, also bends planted legs to hold their feet
  // (FootContactOptions::hold_planted_feet); changes the legs' pose.
  bool hold_planted_feet = false;
};

// One generated frame. Buffers are reused across Step() calls.
struct GeneratedFrame {
  int64_t index = 0;         // 0 for the first generated frame
  std::vector<float> style;  // weights in effect for this frame
  Vector features;           // normalised features (num_features)
  std::vector<double> pose;  // pose row: root position, root and joint exp-maps
  // With the served cleanup: what the walk is doing, and the moments an agent
  // waits for (locomotion_control.h).
  LocomotionState locomotion = LocomotionState::kWalking;
  bool arrived = false;
  bool stopped = false;
  bool started = false;
};

absl::Status Validate(const StyleModel& model, const GeneratorOptions& options);

class Generator {
 public:
  static absl::StatusOr<std::unique_ptr<Generator>> Create(
      std::shared_ptr<const StyleModel> model, const GeneratorOptions& options);

  // Changes the target style. With a transition > 0 the weights in effect
  // move linearly from the current ones to the target over that time;
  // otherwise the next frame uses the target. The target must be of this
  // generator's model.
  void SetStyle(const StyleTarget& target);
  // Steers, stops or starts the served walk from the next frame on
  // (locomotion_control.h). Needs the foot-contact cleanup
  // (GeneratorOptions::foot_contact_cleanup), and for stops the model's
  // standing poses: FAILED_PRECONDITION without.
  absl::Status SetGoal(const LocomotionGoal& goal);
  // The same from unchecked values (StyleTarget::Create's errors).
  absl::Status SetStyle(const std::vector<float>& style,
                        double ramp_seconds = 0);

  ~Generator();

  // Generates the next frame: its chains run as a batch of one (chain_batch.h),
  // so one session and a server batch run the same code.
  void Step(GeneratedFrame* frame);

  // The two halves of Step() around the chains, for stepping many generators
  // as one batch (batch_stepper.h); always called in pairs. PrepareStep
  // brings the paths up to date, fills frame->index and frame->style and
  // returns the chains' slot; FinishStep takes the slot's final visibles:
  // blend, history push, decode, root integration, cleanup.
  ChainSlot* PrepareStep(GeneratedFrame* frame);
  void FinishStep(GeneratedFrame* frame);

  const StyleModel& model() const { return *model_; }
  InterpolationMode mode() const { return options_.mode; }
  int64_t frames_generated() const { return frame_index_; }
  // Weights the next Step() will use (before it advances a ramp).
  const std::vector<float>& style_in_effect() const { return style_in_effect_; }
  // Chains (batch rows) the next Step() runs: one per style in effect for
  // multi-path (both sides of a transition), one for a style label.
  int PathsNextStep() const;
  int gibbs_iterations() const { return gibbs_iterations_.value(); }

 private:
  Generator(std::shared_ptr<const StyleModel> model,
            const GeneratorOptions& options, GibbsCount gibbs);
  absl::Status Seed();
  // For continued_poses: primes the cleanup's smoothing with them and steps
  // past its delay.
  void ContinuePoses();
  void AdvanceStyle();
  void RebuildPaths();
  std::shared_ptr<const StyleModel> model_;
  GeneratorOptions options_;
  const FcrbmWeights& top_;
  GibbsCount gibbs_iterations_;
  float init_noise_;
  Rng rng_;
  int64_t frame_index_ = 0;

  // Style state: the ramp goes from ramp_start_ to ramp_target_ over
  // ramp_frames_.
  std::vector<float> style_in_effect_, ramp_start_, ramp_target_;
  int ramp_frames_ = 0, ramp_done_ = 0;
  bool paths_dirty_ = true;

  // Paths: one row each in the batch matrices below.
  std::vector<float> path_weights_;  // blend weight per path
  // Collapsed form: path p's interaction is sum of w * M_s over path_terms_[p].
  std::vector<std::vector<std::pair<int, float>>> path_terms_;
  // label -> factor gates of every one-hot label (L x F), shared by every
  // generator of the model (SharedStyleGates in generator.cc).
  std::shared_ptr<const Matrix> style_gates_;
  Matrix gates_;  // P x F
  // History of the FCRBM layer's visibles, newest at history_head_.
  Matrix history_;  // order x V ring
  int history_head_ = 0;
  Matrix blended_;  // 1 x V: the previous frame, every path's starting point
  Matrix decoded_;  // 1 x D (HFCRBM)
  std::vector<double> body_centred_;
  RootIntegrator root_;
  std::optional<FootContactCleanup> foot_cleanup_;  // on request
  std::optional<LocomotionControl> locomotion_;     // with the cleanup
  ChainSlot slot_;        // this session's chains, filled by PrepareStep
  Matrix chain_visible_;  // paths x V: the chains' final visibles
  // Step() runs its chains through this (created on first use, so sessions
  // stepped by a server's shared BatchStepper never allocate it).
  std::unique_ptr<ChainBatch> own_chains_;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_GENERATE_GENERATOR_H_
