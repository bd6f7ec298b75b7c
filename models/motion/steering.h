// Steering: where a served walk goes. A locomotion goal (walk to a ground
// point, or walk along a ground direction) becomes, frame by frame, the
// heading the heading hold (heading_hold.h) holds, so the character turns its
// whole walk toward the goal instead of walking where the model's drift takes
// it. The turn is bounded by a rate (the real clips' turn-arounds: 180-236
// degrees in their fastest 3 s, so 60 deg/s by default), so it happens over
// steps, at a walking pace, with no pop.
//
// Body heading and the direction the root travels differ by the gait's own
// crab angle; Steering measures that offset over the last second of travel
// and aims the travel, not the body. Fixed-size state; no allocation per
// frame.
#ifndef STYLEMOTION_MODELS_MOTION_STEERING_H_
#define STYLEMOTION_MODELS_MOTION_STEERING_H_

#include <vector>

#include "models/math/eigen_types.h"

namespace stylemotion {

// A ground-plane goal in the native frame (metres, y up; x and z used).
struct LocomotionGoal {
  enum class Kind {
    kFree,       // hold the heading the walk has (the default)
    kWalkTo,     // walk to (x, z); on arrival, keep walking straight on
    kWalkAlong,  // walk along the direction (x, z), a non-zero vector
    // Not steering: stop and stand, or start walking again (the generator's
    // stop-start blend, stop_start_blend.h); Steering holds the heading.
    kStop,
    kStart,
  };
  Kind kind = Kind::kFree;
  double x = 0, z = 0;
  double arrival_radius = 0.25;  // kWalkTo: arrived within this many metres
  // kWalkTo: stop and stand at the point instead of walking on.
  bool stop_on_arrival = false;
  // The turn rate for this goal (deg/s); 0: SteeringOptions'.
  double max_turn_degrees_per_second = 0;
};

enum class LocomotionState {
  kWalking,
  kTurning,
  kStopping,
  kStanding,
  kStarting
};

struct SteeringOptions {
  double max_turn_degrees_per_second = 60;
  // Near a point the walk would circle at that rate, it turns as fast as the
  // circle through the point needs, up to this (the real clips' turn-arounds
  // peak at 136-346 deg/s over 0.5 s).
  double tight_turn_degrees_per_second = 120;
  // The walk counts as turning while the heading it is turned to differs from
  // the heading held by more than this.
  double turning_degrees = 5;
};

class Steering {
 public:
  Steering(double fps, const SteeringOptions& options = {});

  // Takes effect from the next frame; replaces any goal in progress.
  void SetGoal(const LocomotionGoal& goal);
  // The turn rate of goals that ask for none, from the next frame: the style
  // in effect's own pace (StyleModel::turn_degrees_per_second), in place of
  // SteeringOptions::max_turn_degrees_per_second.
  void SetStyleTurnRate(double degrees_per_second);
  const LocomotionGoal& goal() const { return goal_; }

  // Before a frame's heading is held: the heading (RootHeading convention,
  // radians, unwrapped like `held_heading`) to turn the walk toward, moved
  // from `held_heading` by at most the turn rate's step; `held_heading` when
  // there is no goal or nothing was observed yet.
  double NextHeading(double held_heading);

  // After a frame: the root ground position as served (after every stage) and
  // the heading held. Updates the travel offset and arrival.
  void Observe(double x, double z, double held_heading);

  LocomotionState state() const { return state_; }
  // Ground speed over the last second (m/s), and the distance from the last
  // observed position to a kWalkTo goal's point (infinite for other goals).
  double speed() const { return speed_; }
  double DistanceToGoal() const;
  // True for the one frame on which a kWalkTo goal was reached.
  bool arrived() const { return arrived_; }

  // Forgets the positions seen (the stream starts afresh after a frame the
  // cleanup could not use) but keeps the goal and the crab angle.
  void Restart();

 private:
  // Turn step (radians per frame): the goal's rate, or for a kWalkTo goal
  // `distance` away with the heading `error` off, what the circle through the
  // point needs, up to the tight rate.
  double TurnStep(double error, double distance) const;

  const double fps_;
  double max_step_;          // radians per frame
  const double tight_step_;  // radians per frame
  const double turning_;     // radians
  LocomotionGoal goal_;
  LocomotionState state_ = LocomotionState::kWalking;
  bool arrived_ = false;
  // Last second of root positions (ring buffer) for the travel direction.
  std::vector<double> xs_, zs_;
  int filled_ = 0, next_ = 0;
  int steady_frames_ = 0;           // frames since the steering last turned
  double last_x_ = 0, last_z_ = 0;  // the last observed position
  double speed_ = 0;                // ground speed over the last second
  double offset_;
};

// The fastest turn of a clip (pose rows at `fps`): the largest change of the
// root's heading over any `window_seconds`, per second. On subject 105's
// clips, whose turn-arounds turn 180-236 degrees in 3 s, it is the style's
// turning pace.
double FastestTurnDegreesPerSecond(const MatrixD& poses, double fps,
                                   double window_seconds = 3);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MOTION_STEERING_H_
