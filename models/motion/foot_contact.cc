#include "models/motion/foot_contact.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "common/config_error.h"
#include "models/motion/preprocessing.h"

namespace stylemotion {
namespace {

// Linear fall from 1 (at or below `full`) to 0 (at or above `none`).
double ContactWeight(double height_above_ground, double full, double none) {
  if (height_above_ground <= full) return 1;
  if (height_above_ground >= none) return 0;
  return (none - height_above_ground) / (none - full);
}

// The floor of keep_model_speed applies while the legs step at least this
// fraction of the model's pace.
constexpr double kSteppingFraction = 0.5;
// Below this pace weight (a stop all but done) the model's pace is not
// measured: the root's velocity is too scaled down to read it from.
constexpr double kMinPaceWeight = 0.05;

// x within [lo, hi]; lo when x is not a number.
double Within(double x, double lo, double hi) {
  return std::isfinite(x) ? std::clamp(x, lo, hi) : lo;
}
// Weiszfeld iterations for the geometric median and the distance (m) below
// which a point counts as agreeing exactly.
constexpr int kMedianIterations = 20;
constexpr double kMedianEpsilon = 1e-5;

// The bones on the paths from the root to `bones`, in ascending (parents
// first) order.
std::set<int> FootChain(const mocap::Skeleton& skeleton,
                        const std::array<int, kFootPoints>& bones) {
  std::set<int> chain;
  for (int bone : bones) {
    for (int b = bone; b >= 0; b = skeleton.bones[b].parent) chain.insert(b);
  }
  return chain;
}

}  // namespace

const std::array<const char*, kFootPoints>& FootPointBoneNames() {
  static const std::array<const char*, kFootPoints> names = {
      "ltibia", "lfoot", "ltoes", "rtibia", "rfoot", "rtoes"};
  return names;
}

absl::Status Validate(const FootContactOptions& o) {
  auto invalid = [](absl::string_view field, double value,
                    absl::string_view rule) {
    return ConfigurationError(absl::StrCat("FootContactOptions::", field),
                              absl::StrCat(value), rule);
  };
  if (!(o.full_contact_metres >= 0 && std::isfinite(o.full_contact_metres))) {
    return invalid("full_contact_metres", o.full_contact_metres,
                   "finite and >= 0");
  }
  if (!(o.no_contact_metres > o.full_contact_metres) ||
      !std::isfinite(o.no_contact_metres)) {
    return invalid("no_contact_metres", o.no_contact_metres,
                   absl::StrCat("finite and > full_contact_metres (",
                                o.full_contact_metres, ")"));
  }
  if (!(o.ground_quantile >= 0 && o.ground_quantile <= 0.5)) {
    return invalid("ground_quantile", o.ground_quantile, "in [0, 0.5]");
  }
  if (!(o.lock_weight > 0 && o.lock_weight <= 1)) {
    return invalid("lock_weight", o.lock_weight, "in (0, 1]");
  }
  if (!(o.max_lock_slip_metres > 0) || !std::isfinite(o.max_lock_slip_metres)) {
    return invalid("max_lock_slip_metres", o.max_lock_slip_metres,
                   "finite and > 0");
  }
  if (!(o.heading_average_seconds >= 0.1 && o.heading_average_seconds <= 10)) {
    return invalid("heading_average_seconds", o.heading_average_seconds,
                   "in [0.1, 10]");
  }
  if (!(o.speed_average_seconds > 0 && o.speed_average_seconds <= 10)) {
    return invalid("speed_average_seconds", o.speed_average_seconds,
                   "in (0, 10]");
  }
  if (!(o.min_speed_fraction >= 0 && o.min_speed_fraction <= 1)) {
    return invalid("min_speed_fraction", o.min_speed_fraction, "in [0, 1]");
  }
  if (!(o.lock_delay_seconds >= 0 && o.lock_delay_seconds <= 10)) {
    return invalid("lock_delay_seconds", o.lock_delay_seconds, "in [0, 10]");
  }
  if (!(o.release_seconds >= 0 && o.release_seconds <= 10)) {
    return invalid("release_seconds", o.release_seconds, "in [0, 10]");
  }
  const SteeringOptions& steer = o.steering;
  if (!(steer.max_turn_degrees_per_second > 0 &&
        steer.max_turn_degrees_per_second <= 720)) {
    return invalid("steering.max_turn_degrees_per_second",
                   steer.max_turn_degrees_per_second, "in (0, 720]");
  }
  if (!(steer.turning_degrees >= 0 && steer.turning_degrees <= 180)) {
    return invalid("steering.turning_degrees", steer.turning_degrees,
                   "in [0, 180]");
  }
  return absl::OkStatus();
}

absl::StatusOr<FootContactCalibration> CalibrateFootContact(
    const mocap::Skeleton& skeleton, const std::vector<MatrixD>& clips,
    double fps, const FootContactOptions& options) {
  if (absl::Status s = Validate(options); !s.ok()) return s;
  FootContactCalibration calibration;
  for (int i = 0; i < kFootPoints; ++i) {
    calibration.bones[i] = skeleton.FindBone(FootPointBoneNames()[i]);
    if (calibration.bones[i] < 1) {
      return absl::FailedPreconditionError(
          absl::StrCat("skeleton '", skeleton.name, "' has no bone '",
                       FootPointBoneNames()[i], "' for foot contact"));
    }
  }
  const std::set<int> chain = FootChain(skeleton, calibration.bones);
  if (static_cast<int>(chain.size()) > kMaxFootChainBones) {
    return absl::FailedPreconditionError(absl::StrCat(
        "skeleton '", skeleton.name, "' has ", chain.size(),
        " bones between the root and the feet; foot contact handles at most ",
        kMaxFootChainBones));
  }
  if (clips.empty()) {
    return absl::FailedPreconditionError(
        "the model has no seed clips to calibrate foot contact on");
  }
  std::array<std::vector<double>, kFootPoints> heights;
  for (const MatrixD& poses : clips) {
    for (int t = 0; t < poses.rows(); ++t) {
      const std::vector<Vec3> joints =
          mocap::JointWorldPositions(skeleton, poses.row(t).data());
      for (int i = 0; i < kFootPoints; ++i) {
        heights[i].push_back(joints[calibration.bones[i]].y());
      }
    }
  }
  for (int i = 0; i < kFootPoints; ++i) {
    std::vector<double>& h = heights[i];
    const size_t k = static_cast<size_t>(std::floor(
        options.ground_quantile * static_cast<double>(h.size() - 1)));
    std::nth_element(h.begin(), h.begin() + k, h.end());
    calibration.ground_heights[i] = h[k];
  }
  calibration.fps = fps;
  return calibration;
}

FootContactCleanup::FootContactCleanup(
    const mocap::Skeleton& skeleton, const FootContactCalibration& calibration,
    const FootContactOptions& options)
    : skeleton_(skeleton),
      calibration_(calibration),
      options_(options),
      smoother_(skeleton.pose_size()),
      // Bounded, so that invalid options or calibrations (with which frames
      // pass through) cannot size the heading window.
      heading_(Within(calibration.fps, 1, 1000),
               Within(options.heading_average_seconds, 0.1, 10)),
      steering_(Within(calibration.fps, 1, 1000), options.steering) {
  const std::set<int> needed = FootChain(skeleton_, calibration_.bones);
  // A calibration not made by CalibrateFootContact for this skeleton may name
  // a chain too long for ChainPose, and options may be invalid: then Apply
  // passes frames through.
  if (static_cast<int>(needed.size()) > kMaxFootChainBones) return;
  if (!Validate(options_).ok()) return;
  if (!(calibration_.fps > 0 && calibration_.fps <= 1000)) return;
  release_frames_ = static_cast<int>(
      std::lround(options_.release_seconds * calibration_.fps));
  lock_delay_frames_ = static_cast<int>(
      std::lround(options_.lock_delay_seconds * calibration_.fps));
  speed_rate_ =
      std::min(1.0, 1.0 / (options_.speed_average_seconds * calibration_.fps));
  // Bones are stored parents first, so ascending bone order is a valid FK
  // order.
  std::vector<int> link_of(skeleton_.num_bones(), -1);
  for (int bone : needed) {
    const int parent = skeleton_.bones[bone].parent;
    link_of[bone] = static_cast<int>(chain_.size());
    chain_.push_back({bone, parent < 0 ? -1 : link_of[parent]});
  }
  for (int i = 0; i < kFootPoints; ++i) {
    foot_links_[i] = link_of[calibration_.bones[i]];
  }
  // Each side's ankle point ends the shin that side's leg IK bends.
  for (int side = 0; side < 2; ++side) {
    absl::StatusOr<LegChain> leg =
        FindLegChain(skeleton_, calibration_.bones[kPointsPerFoot * side]);
    if (!leg.ok()) continue;
    legs_[side] = *leg;
    hip_links_[side] = link_of[skeleton_.bones[leg->thigh].parent];
    has_leg_[side] = hip_links_[side] >= 0;
  }
}

void FootContactCleanup::Kinematics(const double* pose_row,
                                    ChainPose* pose) const {
  for (size_t k = 0; k < chain_.size(); ++k) {
    const ChainLink& link = chain_[k];
    const Mat3 local = mocap::LocalRotation(skeleton_, link.bone, pose_row);
    if (link.parent_link < 0) {
      pose->rotations[k] = local;
      pose->positions[k] = Vec3(pose_row[0], pose_row[1], pose_row[2]);
      continue;
    }
    pose->rotations[k] = pose->rotations[link.parent_link] * local;
    pose->positions[k] =
        pose->positions[link.parent_link] +
        pose->rotations[k] * skeleton_.bones[link.bone].bone_vector;
  }
}

void FootContactCleanup::ContactWeights(
    const ChainPose& pose, std::array<double, kFootPoints>* weights) const {
  for (int i = 0; i < kFootPoints; ++i) {
    (*weights)[i] = ContactWeight(
        pose.positions[foot_links_[i]].y() - calibration_.ground_heights[i],
        options_.full_contact_metres, options_.no_contact_metres);
  }
}

void FootContactCleanup::Apply(double* pose_row) {
  if (chain_.empty()) return;
  // A non-finite frame passes through and starts the stream afresh, so one
  // bad frame cannot poison the state every later frame is cleaned with.
  const int size = skeleton_.pose_size();
  for (int c = 0; c < size; ++c) {
    if (!std::isfinite(pose_row[c])) {
      Reset();
      return;
    }
  }
  if (options_.hold_heading) {
    if (heading_.holding()) {
      heading_.TurnTo(steering_.NextHeading(heading_.held_heading()));
    }
    heading_.Apply(pose_row);
  }
  ChainPose pose;
  Kinematics(pose_row, &pose);
  std::array<double, kFootPoints> weights;
  ContactWeights(pose, &weights);
  const double raw_x = pose_row[0], raw_z = pose_row[2];
  MoveRoot(pose, weights, pose_row);
  if (options_.hold_planted_feet) {
    // The root stage only translated the body on the ground.
    const Vec3 moved(pose_row[0] - raw_x, 0, pose_row[2] - raw_z);
    for (size_t k = 0; k < chain_.size(); ++k) pose.positions[k] += moved;
    HoldPlantedFeet(pose, weights, pose_row);
  }
  if (options_.smooth_pose) smoother_.Apply(pose_row);
  if (options_.hold_heading && heading_.holding()) {
    steering_.Observe(pose_row[0], pose_row[2], heading_.held_heading());
  }
}

void FootContactCleanup::MoveRoot(
    const ChainPose& pose, const std::array<double, kFootPoints>& weights,
    double* pose_row) {
  std::array<Vec3, kFootPoints> offsets;
  for (int i = 0; i < kFootPoints; ++i) {
    const Vec3& p = pose.positions[foot_links_[i]];
    offsets[i] = Vec3(p.x() - pose_row[0], 0, p.z() - pose_row[2]);
  }
  const double raw_x = pose_row[0], raw_z = pose_row[2];
  if (has_previous_) {
    // Each contact point asks for the root displacement that keeps it still.
    std::array<double, kFootPoints> c, want_x, want_z;
    double sum = 0, foot_dx = 0, foot_dz = 0;
    for (int i = 0; i < kFootPoints; ++i) {
      c[i] = std::min(previous_weights_[i], weights[i]);
      want_x[i] = -(offsets[i].x() - previous_offsets_[i].x());
      want_z[i] = -(offsets[i].z() - previous_offsets_[i].z());
      sum += c[i];
      foot_dx += c[i] * want_x[i];
      foot_dz += c[i] * want_z[i];
    }
    double dx = raw_x - previous_raw_x_, dz = raw_z - previous_raw_z_;
    if (sum > 0) {
      foot_dx /= sum;
      foot_dz /= sum;
      // The points may disagree (the generated legs need not keep both feet
      // still at once). Slide is measured as speed, so take the weighted
      // geometric median (Weiszfeld iterations from the mean): it keeps the
      // agreeing majority still instead of letting every point slide a little.
      for (int iteration = 0; iteration < kMedianIterations; ++iteration) {
        double wsum = 0, mx = 0, mz = 0;
        for (int i = 0; i < kFootPoints; ++i) {
          if (c[i] <= 0) continue;
          const double distance =
              std::max(kMedianEpsilon,
                       std::hypot(want_x[i] - foot_dx, want_z[i] - foot_dz));
          const double w = c[i] / distance;
          wsum += w;
          mx += w * want_x[i];
          mz += w * want_z[i];
        }
        foot_dx = mx / wsum;
        foot_dz = mz / wsum;
      }
      const double a = std::min(1.0, sum);
      dx = a * foot_dx + (1 - a) * dx;
      dz = a * foot_dz + (1 - a) * dz;
    }
    if (options_.keep_model_speed) {
      // Add what the feet's mean velocity lacks of the model's.
      // The model's own pace: a stop or start scales the root's velocity by
      // the pace weight, and the walk underneath goes on at its pace (not
      // measured while it all but stands).
      const Vec3 model(raw_x - previous_raw_x_, 0, raw_z - previous_raw_z_);
      if (pace_weight_ >= kMinPaceWeight) {
        model_velocity_ +=
            speed_rate_ * (model / pace_weight_ - model_velocity_);
      }
      feet_velocity_ += speed_rate_ * (Vec3(dx, 0, dz) - feet_velocity_);
      // Only what the feet's mean velocity lacks, along the model's, of
      // `min_speed_fraction` of it: where the feet roughly agree with the
      // model they stay still.
      // How fast the contact points move relative to the root: the legs
      // stepping. A pose that stands while its root slides keeps its feet.
      double step = 0;
      if (sum > 0) {
        for (int i = 0; i < kFootPoints; ++i) {
          step += c[i] * std::hypot(want_x[i], want_z[i]);
        }
        step /= sum;
      }
      leg_speed_ += speed_rate_ * (step - leg_speed_);
      const double speed = pace_weight_ * model_velocity_.norm();
      if (speed > 0 && leg_speed_ >= kSteppingFraction * speed) {
        const Vec3 along = model_velocity_.normalized();
        const double deficit =
            options_.min_speed_fraction * speed - feet_velocity_.dot(along);
        if (deficit > 0) {
          dx += deficit * along.x();
          dz += deficit * along.z();
        }
      }
    }
    pose_row[0] = previous_x_ + dx;
    pose_row[2] = previous_z_ + dz;
  }
  has_previous_ = true;
  previous_offsets_ = offsets;
  previous_weights_ = weights;
  previous_raw_x_ = raw_x;
  previous_raw_z_ = raw_z;
  previous_x_ = pose_row[0];
  previous_z_ = pose_row[2];
}

void FootContactCleanup::HoldPlantedFeet(
    const ChainPose& pose, const std::array<double, kFootPoints>& weights,
    double* pose_row) {
  for (int side = 0; side < 2; ++side) {
    const int first = kPointsPerFoot * side;
    Vec3 shift = Vec3::Zero();
    if (release_frames_left_[side] > 0) {
      // Letting go (the foot lifted off, or the leg outran its hold): the
      // shift fades out over a few frames and nothing locks meanwhile.
      --release_frames_left_[side];
      shift = (static_cast<double>(release_frames_left_[side]) /
               (release_frames_ + 1)) *
              release_shift_[side];
    } else {
      // Ground-plane pull back to the locks, weighted by contact.
      Vec3 pull = Vec3::Zero();
      double sum = 0;
      bool outrun = false;
      for (int i = first; i < first + kPointsPerFoot; ++i) {
        const Vec3& p = pose.positions[foot_links_[i]];
        const Vec3 ground(p.x(), 0, p.z());
        if (weights[i] <= 0) {
          locked_[i] = false;
          down_frames_[i] = 0;
          continue;
        }
        down_frames_[i] =
            weights[i] >= options_.lock_weight ? down_frames_[i] + 1 : 0;
        if (!locked_[i]) {
          // A point locks once it has stayed down for lock_delay_seconds: a
          // landing foot still slides to a stop for a frame or two.
          if (down_frames_[i] <= lock_delay_frames_) continue;
          // Lock the point where it is shown: moved by the foot's hold.
          locked_[i] = true;
          locks_[i] = ground + hold_shift_[side];
        }
        outrun |= (locks_[i] - ground).norm() > options_.max_lock_slip_metres;
        pull += weights[i] * (locks_[i] - ground);
        sum += weights[i];
      }
      if (sum > 0 && !outrun) {
        shift = pull / sum;
      } else {
        // The foot lifted off, or the leg carried it too far from its locks
        // (it is swinging): start letting go of the hold, if there is one (a
        // foot with nothing to let go of may lock again at once).
        for (int i = first; i < first + kPointsPerFoot; ++i) locked_[i] = false;
        if (hold_shift_[side].squaredNorm() > 0) {
          release_shift_[side] = hold_shift_[side];
          release_frames_left_[side] = release_frames_;
          shift =
              (static_cast<double>(release_frames_) / (release_frames_ + 1)) *
              release_shift_[side];
        }
      }
    }
    hold_shift_[side] = shift;
    if (!has_leg_[side] || shift.squaredNorm() < 1e-12) continue;
    const int ankle = foot_links_[first];
    ReachWithLeg(skeleton_, legs_[side], pose.rotations[hip_links_[side]],
                 pose.positions[hip_links_[side]],
                 pose.positions[ankle] + shift, pose_row);
  }
}

MatrixD CleanFootContact(const mocap::Skeleton& skeleton,
                         const FootContactCalibration& calibration,
                         const MatrixD& poses,
                         const FootContactOptions& options) {
  MatrixD cleaned = poses;
  FootContactCleanup cleanup(skeleton, calibration, options);
  // MatrixD is row-major, so each pose row is contiguous.
  for (int t = 0; t < cleaned.rows(); ++t) cleanup.Apply(cleaned.row(t).data());
  return cleaned;
}

}  // namespace stylemotion
