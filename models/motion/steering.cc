#include "models/motion/steering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "models/mocap/skeleton.h"
#include "models/motion/preprocessing.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegrees = kPi / 180;
// RootHeading measures the root's x axis (the right hip); CMU's forward is the
// root's z axis, a quarter turn on: travel angle = heading + pi/2 for a walk
// that goes where its body faces.
constexpr double kBodyForward = kPi / 2;
// Below this ground speed (m/s) over the last second the travel direction
// says nothing about the gait's crab angle.
constexpr double kMinTravelSpeed = 0.2;
// Weight per frame of a new crab-angle measurement (about 2 s at 30 fps),
// and how far the crab angle may be from straight ahead: a walk's path and
// body differ by a few degrees, not by a turn.
constexpr double kOffsetRate = 1.0 / 60;
constexpr double kMaxCrab = 25 * kDegrees;

double Wrap(double angle) { return std::remainder(angle, 2 * kPi); }

}  // namespace

Steering::Steering(double fps, const SteeringOptions& options)
    : fps_(fps),
      max_step_(options.max_turn_degrees_per_second * kDegrees / fps),
      tight_step_(std::max(options.max_turn_degrees_per_second,
                           options.tight_turn_degrees_per_second) *
                  kDegrees / fps),
      turning_(options.turning_degrees * kDegrees),
      xs_(std::max(2, static_cast<int>(std::lround(fps))), 0.0),
      zs_(xs_.size(), 0.0),
      offset_(kBodyForward) {}

void Steering::Restart() {
  state_ = LocomotionState::kWalking;
  arrived_ = false;
  filled_ = next_ = steady_frames_ = 0;
  speed_ = 0;
}

void Steering::SetStyleTurnRate(double degrees_per_second) {
  max_step_ = degrees_per_second * kDegrees / fps_;
}

void Steering::SetGoal(const LocomotionGoal& goal) {
  goal_ = goal;
  arrived_ = false;
}

double Steering::NextHeading(double held_heading) {
  arrived_ = false;
  if (filled_ == 0) return held_heading;
  const double x = last_x_, z = last_z_;
  double travel;  // the ground direction to travel in
  double distance = 0;
  switch (goal_.kind) {
    case LocomotionGoal::Kind::kFree:
    case LocomotionGoal::Kind::kStop:
    case LocomotionGoal::Kind::kStart:
      state_ = LocomotionState::kWalking;
      return held_heading;
    case LocomotionGoal::Kind::kWalkTo:
      travel = std::atan2(goal_.z - z, goal_.x - x);
      distance = std::hypot(goal_.z - z, goal_.x - x);
      break;
    case LocomotionGoal::Kind::kWalkAlong:
      travel = std::atan2(goal_.z, goal_.x);
      break;
  }
  // The body heading whose travel points that way, as near the held one.
  const double error = Wrap(travel - offset_ - held_heading);
  state_ = std::abs(error) > turning_ ? LocomotionState::kTurning
                                      : LocomotionState::kWalking;
  const double step = TurnStep(error, distance);
  const double turn = std::clamp(error, -step, step);
  // A turn of more than 0.5 degree this frame (15 deg/s; the crab angle's
  // own corrections are smaller): the last second of travel no
  // longer measures the crab angle.
  if (std::abs(turn) > 0.5 * kDegrees) steady_frames_ = 0;
  return held_heading + turn;
}

double Steering::TurnStep(double error, double distance) const {
  const double base = goal_.max_turn_degrees_per_second > 0
                          ? goal_.max_turn_degrees_per_second * kDegrees / fps_
                          : max_step_;
  if (goal_.kind != LocomotionGoal::Kind::kWalkTo) return base;
  // The circle tangent to the travel through the point has curvature
  // 2 sin(error) / distance; at speed v it needs that times v (rad/s). With
  // a margin, so the walk does not circle a point just inside its reach.
  const double needed =
      1.5 * 2 * std::abs(std::sin(error)) * speed_ / std::max(distance, 0.05);
  return std::clamp(needed / fps_, base, std::max(base, tight_step_));
}

double Steering::DistanceToGoal() const {
  if (goal_.kind != LocomotionGoal::Kind::kWalkTo || filled_ == 0) {
    return std::numeric_limits<double>::infinity();
  }
  return std::hypot(goal_.x - last_x_, goal_.z - last_z_);
}

void Steering::Observe(double x, double z, double held_heading) {
  const int size = static_cast<int>(xs_.size());
  const int oldest = filled_ == size ? next_ : 0;
  if (filled_ == size) {
    const double dx = x - xs_[oldest], dz = z - zs_[oldest];
    speed_ = std::hypot(dx, dz) * fps_ / size;
    if (speed_ > kMinTravelSpeed && steady_frames_ >= size) {
      const double measured = Wrap(std::atan2(dz, dx) - held_heading);
      offset_ += kOffsetRate * Wrap(measured - offset_);
      offset_ =
          std::clamp(offset_, kBodyForward - kMaxCrab, kBodyForward + kMaxCrab);
    }
  }
  ++steady_frames_;
  xs_[next_] = last_x_ = x;
  zs_[next_] = last_z_ = z;
  next_ = (next_ + 1) % size;
  filled_ = std::min(filled_ + 1, size);

  if (goal_.kind == LocomotionGoal::Kind::kWalkTo &&
      std::hypot(goal_.x - x, goal_.z - z) <= goal_.arrival_radius) {
    arrived_ = true;
    // Keep walking straight on: along the direction just travelled.
    goal_.kind = LocomotionGoal::Kind::kFree;
  }
}

double FastestTurnDegreesPerSecond(const MatrixD& poses, double fps,
                                   double window_seconds) {
  const int window =
      std::max(1, static_cast<int>(std::lround(window_seconds * fps)));
  std::vector<double> heading(poses.rows());
  for (Eigen::Index t = 0; t < poses.rows(); ++t) {
    heading[t] = RootHeading(
        mocap::ExpMapToRotation(Vec3(poses(t, 3), poses(t, 4), poses(t, 5))));
    if (t > 0) {
      heading[t] =
          heading[t - 1] + std::remainder(heading[t] - heading[t - 1], 2 * kPi);
    }
  }
  double fastest = 0;
  for (size_t t = window; t < heading.size(); ++t)
    fastest = std::max(fastest, std::abs(heading[t] - heading[t - window]));
  return fastest * 180 / kPi / window_seconds;
}

}  // namespace stylemotion
