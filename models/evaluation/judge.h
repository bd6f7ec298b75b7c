// The automatic judge of the paper's experiment, version 2 (issue 21): five
// criteria a clip must all pass to count as a successful walk, each measured
// on real motion exactly as on the clip judged.
//
//   C1 range of motion  every joint dof within the clips' range +- 10% of it,
//                       in at least 98% of frames
//   C2 physics          finite; enough ground contact; no long flight; no
//                       sinking; root height in the training range +- 10 cm;
//                       little skating
//   C3 a walk           a gait period close to the styles'; their net speed
//                       (no walking on the spot); legs that neither freeze nor
//                       explode; no shaking
//   C4 style position   in the style space (StyleClassifier, joint spread):
//                       a blend within a quarter of the a-b axis of where real
//                       linear blends at that weight sit, and nearer that
//                       segment than any third style; a one-hot clip nearest
//                       its own style
//   C5 style cues       each cue (style_cues.h) within a quarter of the gap
//                       between the styles of the real blend's value where
//                       they differ, within take-to-take tolerance where not;
//                       one-hot: within that tolerance of the style's own
//                       10 s windows' range
//
// The issue-4 C4 (mean posteriors of a 1 s posture-and-swing classifier) is
// kept as a diagnostic (Verdict::c4_v1), outside success(). Every threshold is
// a named constant below or comes from real clips: the training clips' 10 s
// walking windows (StyleReference), real time-warped linear blends of the two
// styles (BlendExpectation) and two takes of one style (TakePair).
// docs/EVALUATION.md explains each.
#ifndef STYLEMOTION_MODELS_EVALUATION_JUDGE_H_
#define STYLEMOTION_MODELS_EVALUATION_JUDGE_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/motion_measures.h"
#include "models/evaluation/real_clips.h"
#include "models/evaluation/style_classifier.h"
#include "models/evaluation/style_cues.h"
#include "models/math/eigen_types.h"

namespace stylemotion::evaluation {

// C1: margin added on each side of a dof's training range, as a fraction of the
// range, and the fraction of frames allowed to leave it.
inline constexpr double kRangeMargin = 0.10;
inline constexpr double kMaxRangeViolationFraction = 0.02;
// Round-off allowance for dofs the clips never move (clavicles, fingers): the
// model refills them with their training mean, which must not count as leaving
// the range.
inline constexpr double kRangeToleranceDegrees = 1e-6;
// C2.
inline constexpr double kMinContactRatio = 0.8;  // g >= 0.8 min(g_a, g_b)
inline constexpr double kMaxFlightRatio = 1.5;   // <= 1.5 max(flight_a, _b)
inline constexpr double kMinFlightAllowanceSeconds = 0.5;
inline constexpr double kMinAboveSinkingFraction = 0.98;
inline constexpr double kRootHeightMarginMetres = 0.10;
inline constexpr double kMaxSkatingRatio = 1.5;  // <= 1.5 max(skate_a, skate_b)
// C3.
inline constexpr double kMinGaitPeakRatio = 0.5;  // >= 0.5 min(peak_a, peak_b)
inline constexpr double kMinPeriodRatio = 0.85;   // x min(P_a, P_b)
inline constexpr double kMaxPeriodRatio = 1.15;   // x max(P_a, P_b)
// Net speed v2: within this band of the real blends' (one-hot: the style's
// straight walking). Real walking windows sit within 0.86-1.10 of their
// style's straight walking (docs/EVALUATION.md gives the real blends' spread);
// a straight walk whose root travels 0.8x or 1.25x falls outside.
inline constexpr double kMinNetSpeedRatio = 0.85;
inline constexpr double kMaxNetSpeedRatio = 1.15;
inline constexpr double kMinLegStdRatio = 0.5;  // x mean(leg_a, leg_b)
inline constexpr double kMaxLegStdRatio = 2.0;
inline constexpr double kMaxJerkRatio = 2.0;  // x max(jerk_a, jerk_b)
// Issue-4 C4, now diagnostic.
inline constexpr double kMinBlendStyleProbability = 0.15;  // each of P(a), P(b)
inline constexpr double kMinBlendPairProbability = 0.7;    // P(a) + P(b)
inline constexpr double kMinOneHotProbability = 0.7;       // P(a)
// C4 and C5 bands for blends: the real linear blend's value at the blend's
// weight, +- this fraction of the distance between the two styles' values
// (at 50/50: from half way to a to half way to b).
inline constexpr double kBlendBandHalfWidth = 0.25;
// C5: a take-to-take tolerance is this percentile of the cue's difference over
// every pair of 10 s windows, one of each take.
inline constexpr double kTakeTolerancePercentile = 0.95;
// Reference windows of the real clips (and the length of a judged clip).
inline constexpr double kWindowSeconds = 10.0;
inline constexpr double kReferenceHopSeconds = 0.5;
inline constexpr double kWalkingSpeedFraction = 0.5;  // of median speed
// A blend expectation is the mean over these pairings of the two clips'
// cycles (AnimationBlendOptions::b_cycle_offset) of kExpectationSeconds of
// their real linear blend. The judged real blends pair cycle k with cycle k.
inline constexpr int kExpectationPairings[] = {1, 2};
inline constexpr double kExpectationSeconds = 30.0;

// A style's reference values: medians over its training clip's walking
// windows; net_speed of its straight walking (Expectation(s, s, 1)).
struct StyleReference {
  int windows = 0;
  double contact_fraction = 0;
  double longest_flight_seconds = 0;
  double foot_skating = 0;
  double gait_peak = 0;
  double gait_period = 0;
  double mean_speed = 0;
  double net_speed = 0;
  double leg_std = 0;
  double joint_jerk = 0;
  double jitter = 0;
  double heading_drift = 0;
  CueValues cues{};
  // C5 for one-hot clips: the lowest and highest cue over the windows.
  CueValues cues_lo{}, cues_hi{};
};

// Where real time-warped linear blends of a and b at weight_a sit
// (kExpectationPairings). With a == b and weight 1: the style's straight
// walking, its own steady cycles one after another. NaN where a measure
// failed (no check passes on it).
struct BlendExpectation {
  double position = 0;   // C4 v2 position t on the a-b axis
  double net_speed = 0;  // m/s
  CueValues cues{};
};

// Everything measured on one clip.
struct ClipMeasurement {
  MotionMeasures motion;
  double range_violation_fraction = 0;      // C1
  std::vector<double> style_probabilities;  // issue-4 C4, mean posteriors
  int moving_windows = 0;                   // C4 v2: windows that move
  Eigen::VectorXd style_position;  // C4 v2: their mean in the style space
  CueValues cues{};                // C5
};

// One test of a criterion: passes when lo <= value <= hi.
struct Check {
  std::string name;  // "C3.period"
  double value = 0;
  double lo = 0;
  double hi = 0;
  bool pass = false;
};

// Where a clip sits on the a-b axis of the style space.
struct AxisPosition {
  double t = 0;  // 0 at a's centroid, 1 at b's
  double segment_distance = 0;
  double nearest_third_distance = 0;  // +inf with two styles only
};

struct Verdict {
  bool c1 = false, c2 = false, c3 = false, c4 = false, c5 = false;
  bool c4_v1 = false;              // diagnostic: the issue-4 C4
  std::vector<Check> checks;       // C1-C5
  std::vector<Check> diagnostics;  // the issue-4 C4's checks
  ClipMeasurement measurement;
  AxisPosition position;  // blends only
  // Reported measures, not criteria.
  double net_speed_ratio =
      0;                     // net speed / the real blend's (one-hot: style's)
  double jitter_ratio = 0;   // jitter / mean of the two styles' real jitter
  double skating_ratio = 0;  // foot skating / mean root ground speed

  bool success() const { return c1 && c2 && c3 && c4 && c5; }
  // "C2.flight 1.20 not in [0, 0.75]; ..." for the failed checks.
  std::string FailureSummary() const;
};

class Judge {
 public:
  // Measures the clips: joint and root-height ranges, both classifiers,
  // references, and the take pair's cue tolerances.
  static absl::StatusOr<std::unique_ptr<Judge>> Create(
      RealClips clips, TakePair takes,
      const StyleClassifierOptions& diagnostic_classifier = {});

  const RealClips& clips() const { return clips_; }
  const TakePair& takes() const { return takes_; }
  // The issue-4 C4's classifier (posteriors), kept as a diagnostic.
  const StyleClassifier& classifier() const { return classifier_; }
  // C4 v2's style space.
  const StyleClassifier& style_space() const { return style_space_; }
  const StyleReference& reference(int style) const {
    return references_[style];
  }
  const CueValues& cue_tolerances() const { return cue_tolerances_; }
  const MeasureSettings& measure_settings() const { return settings_; }
  const std::vector<std::string>& dof_names() const { return dof_names_; }
  const Eigen::MatrixXd& dof_limits() const { return dof_limits_; }  // dofs x 2
  double root_height_lo() const { return root_height_lo_; }
  double root_height_hi() const { return root_height_hi_; }

  ClipMeasurement Measure(const MatrixD& poses) const;
  // The real linear blend of styles a and b at weight_a (cached).
  // Thread-safe.
  BlendExpectation Expectation(int a, int b, double weight_a) const;
  AxisPosition PositionOnAxis(const Eigen::VectorXd& position, int a,
                              int b) const;
  // Judges a clip blending styles a and b (indices into clips()) with weight_a
  // on a; a == b judges a one-hot clip of style a. Thread-safe.
  Verdict Decide(const ClipMeasurement& measurement, int a, int b,
                 double weight_a = 0.5) const;
  Verdict Evaluate(const MatrixD& poses, int a, int b,
                   double weight_a = 0.5) const {
    return Decide(Measure(poses), a, b, weight_a);
  }

 private:
  Judge(RealClips clips, TakePair takes, StyleClassifier classifier,
        StyleClassifier style_space)
      : clips_(std::move(clips)),
        takes_(std::move(takes)),
        classifier_(std::move(classifier)),
        style_space_(std::move(style_space)) {}
  absl::Status MeasureReferences();
  void DecideStyle(const ClipMeasurement& m, int a, int b, double weight_a,
                   const BlendExpectation& expected, Verdict* v) const;

  RealClips clips_;
  TakePair takes_;
  StyleClassifier classifier_;
  StyleClassifier style_space_;
  MeasureSettings settings_;
  std::vector<StyleReference> references_;
  CueValues cue_tolerances_{};
  std::vector<std::string> dof_names_;
  Eigen::MatrixXd dof_limits_;  // [lo, hi] per dof, margin included
  double root_height_lo_ = 0, root_height_hi_ = 0;
  mutable std::mutex expectations_mutex_;
  mutable std::map<std::tuple<int, int, long>, BlendExpectation> expectations_;
};

// The mean style-space position of a clip's moving windows; `windows` gets
// their count (0: no moving window, and an empty vector).
Eigen::VectorXd MeanStylePosition(const StyleClassifier& space,
                                  const MatrixD& poses, int* windows);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_JUDGE_H_
