#include "models/evaluation/judge.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "models/evaluation/animation_blend.h"
#include "models/evaluation/motion_measures.h"

namespace stylemotion::evaluation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Start frames of a clip's 10 s walking windows, every kReferenceHopSeconds.
std::vector<int> ReferenceWindows(const MatrixD& poses, double fps) {
  const int length = static_cast<int>(std::lround(kWindowSeconds * fps));
  const int hop = static_cast<int>(std::lround(kReferenceHopSeconds * fps));
  return WalkingWindows(poses, fps, length, hop, kWalkingSpeedFraction);
}

// A style's reference: medians (and cue ranges) over its clip's walking
// windows.
absl::StatusOr<StyleReference> MeasureStyleReference(
    const RealClip& clip, const RealClips& real,
    const MeasureSettings& settings) {
  const int length = static_cast<int>(std::lround(kWindowSeconds * real.fps));
  const std::vector<int> starts = ReferenceWindows(clip.poses(), real.fps);
  if (starts.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("clip ", clip.trial, " (", clip.style, ") has no ",
                     kWindowSeconds, " s window of walking"));
  }
  std::vector<double> contact, flight, skating, peak, period, speed, leg, jerk,
      jitter, drift;
  std::array<std::vector<double>, kNumCues> cues;
  for (int start : starts) {
    const MatrixD window = clip.poses().middleRows(start, length);
    const MotionMeasures m =
        MeasureMotion(real.skeleton, window, real.fps, settings);
    contact.push_back(m.contact_fraction);
    flight.push_back(m.longest_flight_seconds);
    skating.push_back(m.foot_skating);
    peak.push_back(m.gait_peak);
    period.push_back(m.gait_period);
    speed.push_back(m.mean_speed);
    leg.push_back(m.leg_std);
    jerk.push_back(m.joint_jerk);
    jitter.push_back(m.jitter);
    drift.push_back(m.heading_drift);
    const CueValues c =
        MeasureCues(real.skeleton, window, real.fps, settings, m.gait_period);
    for (int k = 0; k < kNumCues; ++k) cues[k].push_back(c[k]);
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
  ref.jitter = Median(jitter);
  ref.heading_drift = Median(drift);
  for (int k = 0; k < kNumCues; ++k) {
    ref.cues[k] = Median(cues[k]);
    ref.cues_lo[k] = *std::min_element(cues[k].begin(), cues[k].end());
    ref.cues_hi[k] = *std::max_element(cues[k].begin(), cues[k].end());
  }
  return ref;
}

}  // namespace

std::string Verdict::FailureSummary() const {
  std::string out;
  for (const Check& c : checks) {
    if (c.pass) continue;
    absl::StrAppend(&out, out.empty() ? "" : "; ");
    absl::StrAppendFormat(&out, "%s %.4g not in [%.4g, %.4g]", c.name, c.value,
                          c.lo, c.hi);
  }
  return out;
}

Eigen::VectorXd MeanStylePosition(const StyleClassifier& space,
                                  const MatrixD& poses, int* windows) {
  Eigen::VectorXd sum;
  *windows = 0;
  for (const ClassifiedWindow& w : space.ClassifiedWindows(poses)) {
    if (!w.moving) continue;
    sum = *windows == 0 ? w.position : Eigen::VectorXd(sum + w.position);
    ++*windows;
  }
  return *windows > 0 ? Eigen::VectorXd(sum / *windows) : Eigen::VectorXd();
}

absl::StatusOr<std::unique_ptr<Judge>> Judge::Create(
    RealClips clips, TakePair takes,
    const StyleClassifierOptions& diagnostic_classifier) {
  if (absl::Status s = CheckSkeleton(clips.skeleton); !s.ok()) return s;
  if (absl::Status s = CheckCueBones(clips.skeleton); !s.ok()) return s;
  absl::StatusOr<StyleClassifier> classifier =
      StyleClassifier::Train(clips, diagnostic_classifier);
  if (!classifier.ok()) return classifier.status();
  absl::StatusOr<StyleClassifier> space =
      StyleClassifier::Train(clips, StyleClassifierOptions::StyleSpace());
  if (!space.ok()) return space.status();
  std::unique_ptr<Judge> judge(new Judge(std::move(clips), std::move(takes),
                                         *std::move(classifier),
                                         *std::move(space)));
  if (absl::Status s = judge->MeasureReferences(); !s.ok()) return s;
  return judge;
}

absl::Status Judge::MeasureReferences() {
  const RealClips& real = clips_;
  // C1 dof ranges and the root-height range over every frame of every clip.
  dof_names_ = JointDofNames(real.skeleton);
  const int dofs = static_cast<int>(dof_names_.size());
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
  dof_limits_.resize(dofs, 2);
  const Eigen::VectorXd margin =
      (kRangeMargin * (hi - lo)).array() + kRangeToleranceDegrees;
  dof_limits_.col(0) = lo - margin;
  dof_limits_.col(1) = hi + margin;
  root_height_lo_ = height_lo - kRootHeightMarginMetres;
  root_height_hi_ = height_hi + kRootHeightMarginMetres;

  std::vector<MatrixD> phase0;
  std::vector<std::vector<int>> standing;
  for (const RealClip& clip : real.clips) {
    phase0.push_back(clip.poses());
    standing.push_back(StandingFrames(clip, real.fps));
  }
  settings_ = CalibrateMeasureSettings(real.skeleton, phase0, standing);

  // References: medians over each clip's walking windows.
  const int length = static_cast<int>(std::lround(kWindowSeconds * real.fps));
  for (const RealClip& clip : real.clips) {
    absl::StatusOr<StyleReference> ref =
        MeasureStyleReference(clip, real, settings_);
    if (!ref.ok()) return ref.status();
    references_.push_back(*ref);
  }

  // Straight walking: the style's own cycles, time-warped onto themselves.
  for (int s = 0; s < real.num_styles(); ++s) {
    references_[s].net_speed = Expectation(s, s, 1.0).net_speed;
    if (!(references_[s].net_speed > 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("clip ", real.clips[s].trial,
                       " has no straight walking to take a net speed from"));
    }
  }

  // C5 tolerances: how much the two takes' 10 s windows differ.
  std::array<std::vector<CueValues>, 2> take_cues;
  const RealClip* take[2] = {&takes_.first, &takes_.second};
  for (int i = 0; i < 2; ++i) {
    for (int start : ReferenceWindows(take[i]->poses(), real.fps)) {
      const MatrixD window = take[i]->poses().middleRows(start, length);
      const MotionMeasures m =
          MeasureMotion(real.skeleton, window, real.fps, settings_);
      take_cues[i].push_back(MeasureCues(real.skeleton, window, real.fps,
                                         settings_, m.gait_period));
    }
    if (take_cues[i].empty()) {
      return absl::InvalidArgumentError(absl::StrCat("take ", take[i]->trial,
                                                     " has no ", kWindowSeconds,
                                                     " s window of walking"));
    }
  }
  for (int k = 0; k < kNumCues; ++k) {
    std::vector<double> differences;
    for (const CueValues& x : take_cues[0]) {
      for (const CueValues& y : take_cues[1]) {
        differences.push_back(std::abs(x[k] - y[k]));
      }
    }
    cue_tolerances_[k] = Percentile(differences, kTakeTolerancePercentile);
  }
  return absl::OkStatus();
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
  out.style_position =
      MeanStylePosition(style_space_, poses, &out.moving_windows);
  out.cues = MeasureCues(clips_.skeleton, poses, clips_.fps, settings_,
                         out.motion.gait_period);
  return out;
}

BlendExpectation Judge::Expectation(int a, int b, double weight_a) const {
  const auto key =
      std::make_tuple(a, b, static_cast<long>(std::lround(weight_a * 1e6)));
  {
    std::lock_guard<std::mutex> lock(expectations_mutex_);
    if (auto it = expectations_.find(key); it != expectations_.end()) {
      return it->second;
    }
  }
  // Measured outside the lock (two threads may both measure it; the results
  // are equal). The mean over the pairings kExpectationPairings of the two
  // clips' cycles, none of which a judged real blend (pairing 0) uses; a
  // measure that fails on any pairing is NaN, so that no check passes on it.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BlendExpectation e;
  e.cues.fill(0);
  const int pairings = static_cast<int>(std::size(kExpectationPairings));
  for (int offset : kExpectationPairings) {
    AnimationBlendOptions options;
    options.weight_a = weight_a;
    options.b_cycle_offset = offset;
    options.frames =
        static_cast<int>(std::lround(kExpectationSeconds * clips_.fps));
    const absl::StatusOr<MatrixD> blend = TimeWarpedBlend(
        clips_.skeleton, clips_.clips[a], clips_.clips[b], clips_.fps, options);
    const ClipMeasurement m = blend.ok() ? Measure(*blend) : ClipMeasurement{};
    const bool moving = blend.ok() && m.moving_windows > 0;
    e.position += moving && a != b
                      ? PositionOnAxis(m.style_position, a, b).t / pairings
                      : (a != b ? nan : 0);
    e.net_speed += m.motion.net_speed.windows > 0
                       ? m.motion.net_speed.speed / pairings
                       : nan;
    for (int k = 0; k < kNumCues; ++k) {
      e.cues[k] += blend.ok() ? m.cues[k] / pairings : nan;
    }
  }
  std::lock_guard<std::mutex> lock(expectations_mutex_);
  expectations_.emplace(key, e);
  return e;
}

AxisPosition Judge::PositionOnAxis(const Eigen::VectorXd& position, int a,
                                   int b) const {
  const Eigen::MatrixXd& centroids = style_space_.centroids();
  if (position.size() != centroids.rows()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  const Eigen::VectorXd axis = centroids.col(b) - centroids.col(a);
  AxisPosition out;
  out.t = (position - centroids.col(a)).dot(axis) / axis.squaredNorm();
  const double clamped = std::clamp(out.t, 0.0, 1.0);
  out.segment_distance = (position - centroids.col(a) - clamped * axis).norm();
  out.nearest_third_distance = kInf;
  for (int s = 0; s < centroids.cols(); ++s) {
    if (s == a || s == b) continue;
    out.nearest_third_distance = std::min(out.nearest_third_distance,
                                          (position - centroids.col(s)).norm());
  }
  return out;
}

Verdict Judge::Decide(const ClipMeasurement& measurement, int a, int b,
                      double weight_a) const {
  Verdict v;
  v.measurement = measurement;
  const MotionMeasures& m = measurement.motion;
  const StyleReference& ra = references_[a];
  const StyleReference& rb = references_[b];
  const bool blend = a != b;
  const BlendExpectation expected = Expectation(a, b, blend ? weight_a : 1.0);
  auto add = [&v](const std::string& name, double value, double lo, double hi) {
    // A non-finite value (a NaN from a broken clip) never passes.
    const bool pass = std::isfinite(value) && value >= lo && value <= hi;
    v.checks.push_back({name, value, lo, hi, pass});
    return pass;
  };
  const bool finite = add("C2.finite", m.finite ? 1 : 0, 1, 1);

  v.c1 = add("C1.range", measurement.range_violation_fraction, 0,
             kMaxRangeViolationFraction) &&
         finite;

  bool c2 = finite;
  c2 &= add(
      "C2.contact", m.contact_fraction,
      kMinContactRatio * std::min(ra.contact_fraction, rb.contact_fraction), 1);
  c2 &= add("C2.flight", m.longest_flight_seconds, 0,
            std::max(kMinFlightAllowanceSeconds,
                     kMaxFlightRatio * std::max(ra.longest_flight_seconds,
                                                rb.longest_flight_seconds)));
  c2 &=
      add("C2.sinking", m.above_sinking_fraction, kMinAboveSinkingFraction, 1);
  c2 &= add("C2.root_height_min", m.root_height_min, root_height_lo_, kInf);
  c2 &= add("C2.root_height_max", m.root_height_max, -kInf, root_height_hi_);
  c2 &= add("C2.skating", m.foot_skating, 0,
            kMaxSkatingRatio * std::max(ra.foot_skating, rb.foot_skating));
  v.c2 = c2;

  const double speed = expected.net_speed;
  bool c3 = finite;
  c3 &= add("C3.gait_peak", m.gait_period > 0 ? m.gait_peak : 0,
            kMinGaitPeakRatio * std::min(ra.gait_peak, rb.gait_peak), 1);
  c3 &= add("C3.period", m.gait_period,
            kMinPeriodRatio * std::min(ra.gait_period, rb.gait_period),
            kMaxPeriodRatio * std::max(ra.gait_period, rb.gait_period));
  c3 &= add("C3.net_speed", m.net_speed.speed, kMinNetSpeedRatio * speed,
            kMaxNetSpeedRatio * speed);
  const double leg = 0.5 * (ra.leg_std + rb.leg_std);
  c3 &= add("C3.leg_std", m.leg_std, kMinLegStdRatio * leg,
            kMaxLegStdRatio * leg);
  c3 &= add("C3.jerk", m.joint_jerk, 0,
            kMaxJerkRatio * std::max(ra.joint_jerk, rb.joint_jerk));
  v.c3 = c3;

  DecideStyle(measurement, a, b, weight_a, expected, &v);
  v.c4 = v.c4 && finite;
  v.c5 = v.c5 && finite;

  v.net_speed_ratio = speed > 0 ? m.net_speed.speed / speed : 0;
  const double jitter = 0.5 * (ra.jitter + rb.jitter);
  v.jitter_ratio = jitter > 0 ? m.jitter / jitter : 0;
  v.skating_ratio = m.mean_speed > 0 ? m.foot_skating / m.mean_speed : 0;
  return v;
}

// C4 v2, C5 and the diagnostic issue-4 C4.
void Judge::DecideStyle(const ClipMeasurement& m, int a, int b, double weight_a,
                        const BlendExpectation& expected, Verdict* v) const {
  auto add = [v](const std::string& name, double value, double lo, double hi) {
    const bool pass = std::isfinite(value) && value >= lo && value <= hi;
    v->checks.push_back({name, value, lo, hi, pass});
    return pass;
  };
  const bool blend = a != b;

  // C4 v2. Every ratio below is a distance over the distance it must beat.
  bool c4 = add("C4.moving_windows", m.moving_windows, 1, kInf);
  if (c4 && !blend) {
    const Eigen::MatrixXd& centroids = style_space_.centroids();
    double own = 0, other = kInf;
    for (int s = 0; s < centroids.cols(); ++s) {
      const double d = (m.style_position - centroids.col(s)).norm();
      if (s == a) {
        own = d;
      } else {
        other = std::min(other, d);
      }
    }
    c4 &= add("C4.own_over_nearest_other", own / other, 0, 1);
  } else if (c4) {
    v->position = PositionOnAxis(m.style_position, a, b);
    // Where real blends at this weight sit, +- a quarter of the a-b axis.
    c4 &= add("C4.position", v->position.t,
              expected.position - kBlendBandHalfWidth,
              expected.position + kBlendBandHalfWidth);
    c4 &= add("C4.segment_over_third",
              v->position.segment_distance / v->position.nearest_third_distance,
              0, 1);
  }
  v->c4 = c4;

  // C5: cues between the styles where two takes of one style differ less.
  bool c5 = true;
  const CueValues& ca = references_[a].cues;
  const CueValues& cb = references_[b].cues;
  for (int k = 0; k < kNumCues; ++k) {
    const double tolerance = cue_tolerances_[k];
    const std::string name = absl::StrCat("C5.", CueName(k));
    const double lo = std::min(ca[k], cb[k]), hi = std::max(ca[k], cb[k]);
    if (!blend) {
      // As any real window of the style, give or take a second take.
      c5 &= add(name, m.cues[k], references_[a].cues_lo[k] - tolerance,
                references_[a].cues_hi[k] + tolerance);
    } else if (hi - lo > tolerance) {
      // Where real blends at this weight are, +- a quarter of the gap.
      const double half = kBlendBandHalfWidth * (hi - lo);
      c5 &= add(name, m.cues[k], expected.cues[k] - half,
                expected.cues[k] + half);
    } else {
      c5 &= add(name, m.cues[k], hi - tolerance, lo + tolerance);
    }
  }
  v->c5 = c5;

  // The issue-4 C4, diagnostic only.
  const std::vector<double>& p = m.style_probabilities;
  auto diagnose = [v](const std::string& name, double value, double lo,
                      double hi) {
    const bool pass = std::isfinite(value) && value >= lo && value <= hi;
    v->diagnostics.push_back({name, value, lo, hi, pass});
    return pass;
  };
  bool c4_v1 = true;
  if (!blend) {
    c4_v1 &= diagnose("C4v1.p_style", p[a], kMinOneHotProbability, 1);
  } else {
    c4_v1 &= diagnose("C4v1.p_a", p[a], kMinBlendStyleProbability, 1);
    c4_v1 &= diagnose("C4v1.p_b", p[b], kMinBlendStyleProbability, 1);
    c4_v1 &= diagnose("C4v1.p_a_plus_b", p[a] + p[b], kMinBlendPairProbability,
                      kInf);
  }
  v->c4_v1 = c4_v1 && m.motion.finite;
}

}  // namespace stylemotion::evaluation
