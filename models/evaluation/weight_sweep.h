// Beside the experiment: how the judge sees a blend as its weight moves from
// one style to the other. For each approach, every ordered pair of styles
// (seeded by the first) and each weight of the first style, one clip is
// generated (or animation-blended) and judged at that weight: its position on
// the a-b axis of the style space (C4), C4, C5 and success, and the issue-4
// classifier's mean posteriors (a diagnostic). It shows whether a blend moves
// gradually from a to b, as a style controller should.
#ifndef STYLEMOTION_MODELS_EVALUATION_WEIGHT_SWEEP_H_
#define STYLEMOTION_MODELS_EVALUATION_WEIGHT_SWEEP_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/experiment.h"
#include "models/evaluation/judge.h"
#include "models/model/model.h"
#include "models/motion/foot_contact.h"

namespace stylemotion::evaluation {

struct WeightSweepOptions {
  std::vector<double> weights = {0.1, 0.3, 0.5, 0.7, 0.9};  // of style a
  std::vector<Approach> approaches = {Approach::kHfcrbmMultiPath,
                                      Approach::kAnimationBlend};
  std::vector<std::string> styles;  // empty: every style of the judge
  uint64_t seed = 1;
  double seconds = kWindowSeconds;
  GenerationSettings generation;
  // Judge the model approaches' clips after this cleanup, as the server
  // streams them (the animation blend is never cleaned).
  bool served = false;
  FootContactOptions served_cleanup;
  int threads = 2;
  std::function<void(int done, int total)> progress;  // serialised
};

absl::Status Validate(const WeightSweepOptions& options);

// One (approach, weight) cell, over every ordered pair.
struct WeightSweepPoint {
  Approach approach = Approach::kHfcrbmMultiPath;
  double weight_a = 0.5;
  int clips = 0;
  double mean_p_a = 0, mean_p_b = 0, mean_p_other = 0;  // mean posteriors
  // Fraction of clips whose most probable style is a, b, or another one.
  double top_a = 0, top_b = 0, top_other = 0;
  // Fraction of clips that pass the issue-4 C4's blend test (P(a), P(b) >=
  // 0.15, sum >= 0.7).
  double c4_blend_rate = 0;
  // Judge v2 at this weight: mean position t (0 = a, 1 = b) over the clips
  // with a moving window, and the fraction of clips passing C4, C5 and all
  // criteria.
  double mean_position = 0;
  int positioned_clips = 0;
  double c4_rate = 0, c5_rate = 0, success_rate = 0;
};

// One clip of the sweep, as the judge measured it.
struct WeightSweepClip {
  Approach approach = Approach::kHfcrbmMultiPath;
  double weight_a = 0.5;
  int a = 0, b = 0;
  double position = 0;  // C4 position t; NaN without a moving window
  double net_speed = 0;
  CueValues cues{};
};

// The sweep; with `clips` also every clip's measures.
absl::StatusOr<std::vector<WeightSweepPoint>> RunWeightSweep(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    const WeightSweepOptions& options,
    std::vector<WeightSweepClip>* clips = nullptr);

std::string WeightSweepToMarkdown(const std::vector<WeightSweepPoint>& points);

// A style controller (issue 22): for every pair a < b (seeded by a) at the
// weights `low` < `mid` < `high` of a, the fraction of pairs whose positions
// sit in that order along the a-b axis (t falls as a's weight rises), whose
// net speed moves monotonically with the weight, and whose cues each do.
// Empty when the sweep lacks any of the three weights.
std::string StyleControllerToMarkdown(const std::vector<WeightSweepClip>& clips,
                                      double low = 0.3, double mid = 0.5,
                                      double high = 0.7);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_WEIGHT_SWEEP_H_
