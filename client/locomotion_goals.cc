#include "client/locomotion_goals.h"

namespace stylemotion::client {
namespace {
v1::Vec3 MakeVec3(double x, double y, double z) {
  v1::Vec3 v;
  v.set_x(static_cast<float>(x));
  v.set_y(static_cast<float>(y));
  v.set_z(static_cast<float>(z));
  return v;
}
}  // namespace

v1::LocomotionGoal WalkTo(double x, double y, double z,
                          double arrival_radius_metres) {
  v1::LocomotionGoal goal;
  *goal.mutable_walk_to() = MakeVec3(x, y, z);
  goal.set_arrival_radius_metres(static_cast<float>(arrival_radius_metres));
  return goal;
}

v1::LocomotionGoal WalkAlong(double x, double y, double z) {
  v1::LocomotionGoal goal;
  *goal.mutable_walk_along() = MakeVec3(x, y, z);
  return goal;
}

v1::LocomotionGoal WalkOn() {
  v1::LocomotionGoal goal;
  goal.set_walk_on(true);
  return goal;
}

v1::LocomotionGoal WalkToAndStop(double x, double y, double z,
                                 double arrival_radius_metres) {
  v1::LocomotionGoal goal = WalkTo(x, y, z, arrival_radius_metres);
  goal.set_stop_on_arrival(true);
  return goal;
}

v1::LocomotionGoal Stop() {
  v1::LocomotionGoal goal;
  goal.set_stop(true);
  return goal;
}

v1::LocomotionGoal Start() {
  v1::LocomotionGoal goal;
  goal.set_start(true);
  return goal;
}

}  // namespace stylemotion::client
