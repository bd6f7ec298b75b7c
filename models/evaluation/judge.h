// The automatic judge of the paper's experiment (issue 4): four criteria a clip
// must all pass to count as a successful walk, each measured on the real
// training clips of the two styles being blended exactly as on the clip judged.
//
//   C1 range of motion  every joint dof within the eight clips' range +- 10% of
//   it,
//                       in at least 98% of frames
//   C2 physics          finite; enough ground contact; no long flight; no
//   sinking;
//                       root height in the training range +- 10 cm; little
//                       skating
//   C3 a walk           a gait period close to the styles'; their pace; legs
//   that
//                       neither freeze nor explode; no shaking
//   C4 both styles      a style classifier sees both styles (blend) or the
//   style
//                       (one-hot)
//
// Every threshold is a named constant below, fixed before any result was seen
// and explained in docs/EVALUATION.md. A style's reference values are medians
// over the 10 s walking windows of its training clip (RealClips,
// WalkingWindows).
#ifndef STYLEMOTION_MODELS_EVALUATION_JUDGE_H_
#define STYLEMOTION_MODELS_EVALUATION_JUDGE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/eigen_types.h"
#include "models/evaluation/motion_measures.h"
#include "models/evaluation/real_clips.h"
#include "models/evaluation/style_classifier.h"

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
inline constexpr double kMaxFlightRatio =
    1.5;  // <= 1.5 max(flight_a, flight_b)
inline constexpr double kMinFlightAllowanceSeconds = 0.5;
inline constexpr double kMinAboveSinkingFraction = 0.98;
inline constexpr double kRootHeightMarginMetres = 0.10;
inline constexpr double kMaxSkatingRatio = 1.5;  // <= 1.5 max(skate_a, skate_b)
// C3.
inline constexpr double kMinGaitPeakRatio = 0.5;  // >= 0.5 min(peak_a, peak_b)
inline constexpr double kMinPeriodRatio = 0.85;   // x min(P_a, P_b)
inline constexpr double kMaxPeriodRatio = 1.15;   // x max(P_a, P_b)
inline constexpr double kMinSpeedRatio = 0.5;     // x min(speed_a, speed_b)
inline constexpr double kMaxSpeedRatio = 1.5;     // x max(speed_a, speed_b)
inline constexpr double kMinLegStdRatio = 0.5;    // x mean(leg_a, leg_b)
inline constexpr double kMaxLegStdRatio = 2.0;
inline constexpr double kMaxJerkRatio = 2.0;  // x max(jerk_a, jerk_b)
// C4.
inline constexpr double kMinBlendStyleProbability = 0.15;  // each of P(a), P(b)
inline constexpr double kMinBlendPairProbability = 0.7;    // P(a) + P(b)
inline constexpr double kMinOneHotProbability = 0.7;       // P(a)
// Reference windows of the real clips (and the length of a judged clip).
inline constexpr double kWindowSeconds = 10.0;
inline constexpr double kReferenceHopSeconds = 0.5;
inline constexpr double kWalkingSpeedFraction =
    0.5;  // of the clip's median speed

// A style's reference values: medians over its training clip's walking windows.
struct StyleReference {
  int windows = 0;
  double contact_fraction = 0;
  double longest_flight_seconds = 0;
  double foot_skating = 0;
  double gait_peak = 0;
  double gait_period = 0;
  double mean_speed = 0;
  double leg_std = 0;
  double joint_jerk = 0;
  double heading_drift = 0;
};

// Everything measured on one clip.
struct ClipMeasurement {
  MotionMeasures motion;
  double range_violation_fraction = 0;      // C1
  std::vector<double> style_probabilities;  // C4, mean posterior per style
};

// One test of a criterion: passes when lo <= value <= hi.
struct Check {
  std::string name;  // "C3.period"
  double value = 0;
  double lo = 0;
  double hi = 0;
  bool pass = false;
};

struct Verdict {
  bool c1 = false, c2 = false, c3 = false, c4 = false;
  std::vector<Check> checks;
  ClipMeasurement measurement;

  bool success() const { return c1 && c2 && c3 && c4; }
  // "C2.flight 1.20 not in [0, 0.75]; ..." for the failed checks.
  std::string FailureSummary() const;
};

class Judge {
 public:
  // Measures the clips: joint and root-height ranges, the classifier,
  // references.
  static absl::StatusOr<std::unique_ptr<Judge>> Create(
      RealClips clips, const StyleClassifierOptions& classifier_options = {});

  const RealClips& clips() const { return clips_; }
  const StyleClassifier& classifier() const { return classifier_; }
  const StyleReference& reference(int style) const {
    return references_[style];
  }
  const MeasureSettings& measure_settings() const { return settings_; }
  const std::vector<std::string>& dof_names() const { return dof_names_; }
  const Eigen::MatrixXd& dof_limits() const { return dof_limits_; }  // dofs x 2
  double root_height_lo() const { return root_height_lo_; }
  double root_height_hi() const { return root_height_hi_; }

  ClipMeasurement Measure(const MatrixD& poses) const;
  // Judges a clip of blending styles a and b (indices into clips()); a == b
  // judges a one-hot clip of style a. Thread-safe.
  Verdict Decide(const ClipMeasurement& measurement, int a, int b) const;
  Verdict Evaluate(const MatrixD& poses, int a, int b) const {
    return Decide(Measure(poses), a, b);
  }

 private:
  explicit Judge(RealClips clips, StyleClassifier classifier)
      : clips_(std::move(clips)), classifier_(std::move(classifier)) {}

  RealClips clips_;
  StyleClassifier classifier_;
  MeasureSettings settings_;
  std::vector<StyleReference> references_;
  std::vector<std::string> dof_names_;
  Eigen::MatrixXd dof_limits_;  // [lo, hi] per dof, margin included
  double root_height_lo_ = 0, root_height_hi_ = 0;
};

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_JUDGE_H_
