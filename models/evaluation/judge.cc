#include "models/evaluation/judge.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace stylemotion::evaluation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

std::string Verdict::FailureSummary() const {
  std::string out;
  for (const Check& c : checks) {
    if (c.pass) continue;
    absl::StrAppend(&out, out.empty() ? "" : "; ");
    absl::StrAppendFormat(
        &out, "%s %.4g not in [%.4g, %.4g]", c.name, c.value, c.lo, c.hi);
  }
  return out;
}

absl::StatusOr<std::unique_ptr<Judge>> Judge::Create(
    RealClips clips, const StyleClassifierOptions& classifier_options) {
  if (absl::Status s = CheckSkeleton(clips.skeleton); !s.ok()) return s;
  absl::StatusOr<StyleClassifier> classifier =
      StyleClassifier::Train(clips, classifier_options);
  if (!classifier.ok()) return classifier.status();
  std::unique_ptr<Judge> judge(
      new Judge(std::move(clips), *std::move(classifier)));
  const RealClips& real = judge->clips_;

  // C1 dof ranges and the root-height range over every frame of every clip.
  judge->dof_names_ = JointDofNames(real.skeleton);
  const int dofs = static_cast<int>(judge->dof_names_.size());
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(dofs, kInf);
  Eigen::VectorXd hi = Eigen::VectorXd::Constant(dofs, -kInf);
  double height_lo = kInf, height_hi = -kInf;
  for (const RealClip& clip : real.clips) {
    for (const MatrixD& poses : clip.phase_poses) {
      const MatrixD angles = JointDofAngles(real.skeleton, poses);
      lo = lo.cwiseMin(angles.colwise().minCoeff().transpose());
      hi = hi.cwiseMax(angles.colwise().maxCoeff().transpose());
      height_lo = std::min(height_lo, poses.col(1).minCoeff());
      height_hi = std::max(height_hi, poses.col(1).maxCoeff());
    }
  }
  judge->dof_limits_.resize(dofs, 2);
  const Eigen::VectorXd margin =
      (kRangeMargin * (hi - lo)).array() + kRangeToleranceDegrees;
  judge->dof_limits_.col(0) = lo - margin;
  judge->dof_limits_.col(1) = hi + margin;
  judge->root_height_lo_ = height_lo - kRootHeightMarginMetres;
  judge->root_height_hi_ = height_hi + kRootHeightMarginMetres;

  std::vector<MatrixD> phase0;
  std::vector<std::vector<int>> standing;
  for (const RealClip& clip : real.clips) {
    phase0.push_back(clip.poses());
    standing.push_back(StandingFrames(clip, real.fps));
  }
  judge->settings_ = CalibrateMeasureSettings(real.skeleton, phase0, standing);

  // References: medians over each clip's walking windows.
  const int length = static_cast<int>(std::lround(kWindowSeconds * real.fps));
  const int hop =
      static_cast<int>(std::lround(kReferenceHopSeconds * real.fps));
  for (const RealClip& clip : real.clips) {
    const std::vector<int> starts = WalkingWindows(
        clip.poses(), real.fps, length, hop, kWalkingSpeedFraction);
    if (starts.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("clip ",
                                                     clip.trial,
                                                     " (",
                                                     clip.style,
                                                     ") has no ",
                                                     kWindowSeconds,
                                                     " s window of walking"));
    }
    std::vector<double> contact, flight, skating, peak, period, speed, leg,
        jerk, drift;
    for (int start : starts) {
      const MotionMeasures m =
          MeasureMotion(real.skeleton,
                        clip.poses().middleRows(start, length),
                        real.fps,
                        judge->settings_);
      contact.push_back(m.contact_fraction);
      flight.push_back(m.longest_flight_seconds);
      skating.push_back(m.foot_skating);
      peak.push_back(m.gait_peak);
      period.push_back(m.gait_period);
      speed.push_back(m.mean_speed);
      leg.push_back(m.leg_std);
      jerk.push_back(m.joint_jerk);
      drift.push_back(m.heading_drift);
    }
    StyleReference ref;
    ref.windows = static_cast<int>(starts.size());
    ref.contact_fraction = Median(contact);
    ref.longest_flight_seconds = Median(flight);
    ref.foot_skating = Median(skating);
    ref.gait_peak = Median(peak);
    ref.gait_period = Median(period);
    ref.mean_speed = Median(speed);
    ref.leg_std = Median(leg);
    ref.joint_jerk = Median(jerk);
    ref.heading_drift = Median(drift);
    judge->references_.push_back(ref);
  }
  return judge;
}

ClipMeasurement Judge::Measure(const MatrixD& poses) const {
  ClipMeasurement out;
  out.motion = MeasureMotion(clips_.skeleton, poses, clips_.fps, settings_);
  out.style_probabilities.assign(clips_.num_styles(), 0.0);
  if (!out.motion.finite || poses.rows() == 0) {
    out.range_violation_fraction = 1;
    return out;
  }
  const MatrixD angles = JointDofAngles(clips_.skeleton, poses);
  int violating = 0;
  for (int t = 0; t < angles.rows(); ++t) {
    for (int d = 0; d < angles.cols(); ++d) {
      if (angles(t, d) < dof_limits_(d, 0) ||
          angles(t, d) > dof_limits_(d, 1)) {
        ++violating;
        break;
      }
    }
  }
  out.range_violation_fraction = static_cast<double>(violating) / angles.rows();
  out.style_probabilities = classifier_.MeanPosterior(poses);
  return out;
}

Verdict Judge::Decide(const ClipMeasurement& measurement, int a, int b) const {
  Verdict v;
  v.measurement = measurement;
  const MotionMeasures& m = measurement.motion;
  const StyleReference& ra = references_[a];
  const StyleReference& rb = references_[b];
  auto add = [&v](const std::string& name, double value, double lo, double hi) {
    // A non-finite value (a NaN from a broken clip) never passes.
    const bool pass = std::isfinite(value) && value >= lo && value <= hi;
    v.checks.push_back({name, value, lo, hi, pass});
    return pass;
  };
  const bool finite = add("C2.finite", m.finite ? 1 : 0, 1, 1);

  v.c1 = add("C1.range",
             measurement.range_violation_fraction,
             0,
             kMaxRangeViolationFraction) &&
         finite;

  bool c2 = finite;
  c2 &=
      add("C2.contact",
          m.contact_fraction,
          kMinContactRatio * std::min(ra.contact_fraction, rb.contact_fraction),
          1);
  c2 &= add("C2.flight",
            m.longest_flight_seconds,
            0,
            std::max(kMinFlightAllowanceSeconds,
                     kMaxFlightRatio * std::max(ra.longest_flight_seconds,
                                                rb.longest_flight_seconds)));
  c2 &=
      add("C2.sinking", m.above_sinking_fraction, kMinAboveSinkingFraction, 1);
  c2 &= add("C2.root_height_min", m.root_height_min, root_height_lo_, kInf);
  c2 &= add("C2.root_height_max", m.root_height_max, -kInf, root_height_hi_);
  c2 &= add("C2.skating",
            m.foot_skating,
            0,
            kMaxSkatingRatio * std::max(ra.foot_skating, rb.foot_skating));
  v.c2 = c2;

  bool c3 = finite;
  c3 &= add("C3.gait_peak",
            m.gait_period > 0 ? m.gait_peak : 0,
            kMinGaitPeakRatio * std::min(ra.gait_peak, rb.gait_peak),
            1);
  c3 &= add("C3.period",
            m.gait_period,
            kMinPeriodRatio * std::min(ra.gait_period, rb.gait_period),
            kMaxPeriodRatio * std::max(ra.gait_period, rb.gait_period));
  c3 &= add("C3.speed",
            m.mean_speed,
            kMinSpeedRatio * std::min(ra.mean_speed, rb.mean_speed),
            kMaxSpeedRatio * std::max(ra.mean_speed, rb.mean_speed));
  const double leg = 0.5 * (ra.leg_std + rb.leg_std);
  c3 &= add(
      "C3.leg_std", m.leg_std, kMinLegStdRatio * leg, kMaxLegStdRatio * leg);
  c3 &= add("C3.jerk",
            m.joint_jerk,
            0,
            kMaxJerkRatio * std::max(ra.joint_jerk, rb.joint_jerk));
  v.c3 = c3;

  const std::vector<double>& p = measurement.style_probabilities;
  bool c4 = finite;
  if (a == b) {
    c4 &= add("C4.p_style", p[a], kMinOneHotProbability, 1);
  } else {
    c4 &= add("C4.p_a", p[a], kMinBlendStyleProbability, 1);
    c4 &= add("C4.p_b", p[b], kMinBlendStyleProbability, 1);
    c4 &= add("C4.p_a_plus_b", p[a] + p[b], kMinBlendPairProbability, kInf);
  }
  v.c4 = c4;
  return v;
}

}  // namespace stylemotion::evaluation
