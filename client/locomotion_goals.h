// Locomotion goals for LiveSession::SetGoal and LiveSession::Options::goal,
// in the session's coordinates (only the ground-plane components count): walk
// to a point (then walk on, or stop there), along a direction, clear the goal
// and walk on, stop and stand, start again.
#ifndef STYLEMOTION_CLIENT_LOCOMOTION_GOALS_H_
#define STYLEMOTION_CLIENT_LOCOMOTION_GOALS_H_

#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

namespace v1 = ::stylemotion::v1;

// arrival_radius_metres 0: the server's 0.25 m.
v1::LocomotionGoal WalkTo(double x, double y, double z,
                          double arrival_radius_metres = 0);
v1::LocomotionGoal WalkAlong(double x, double y, double z);
v1::LocomotionGoal WalkOn();
// Walks to the point and stands there (SessionStarted.can_stop).
v1::LocomotionGoal WalkToAndStop(double x, double y, double z,
                                 double arrival_radius_metres = 0);
v1::LocomotionGoal Stop();
v1::LocomotionGoal Start();

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_LOCOMOTION_GOALS_H_
