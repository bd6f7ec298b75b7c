// LocomotionGoal and GoalUpdate -> GoalChange (requests.h).
#include <algorithm>
#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "server/conversions.h"
#include "server/requests.h"

namespace stylemotion::server {
namespace {

// Goals farther than this from the origin (metres, native) are refused: no
// walk gets there, and a float that far has lost the precision to arrive.
constexpr double kMaxGoalMetres = 10000;
constexpr double kMaxArrivalRadiusMetres = 10;
constexpr double kMaxTurnDegreesPerSecond = 360;

bool Finite(const v1::Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

std::string Describe(const v1::Vec3& v) {
  return absl::StrCat("(", v.x(), ", ", v.y(), ", ", v.z(), ")");
}

absl::Status CheckAbility(const v1::LocomotionGoal& goal, GoalAbility ability,
                          const std::string& field) {
  if (!ability.steer) {
    return absl::FailedPreconditionError(absl::StrCat(
        field,
        ": a locomotion goal steers the served cleanup, and this "
        "session has none (raw_motion, or a model without foot contact)"));
  }
  const bool stops = goal.target_case() == v1::LocomotionGoal::kStop ||
                     goal.target_case() == v1::LocomotionGoal::kStart ||
                     goal.stop_on_arrival();
  if (stops && !ability.stop) {
    return absl::FailedPreconditionError(absl::StrCat(
        field,
        ": this model has no standing poses, so its sessions cannot "
        "stop (add them with stylemotion-train --add_locomotion_to)"));
  }
  if (goal.stop_on_arrival() &&
      goal.target_case() != v1::LocomotionGoal::kWalkTo) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".stop_on_arrival = true; only a walk_to goal arrives"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<LocomotionGoal> GoalFromProto(const v1::LocomotionGoal& goal,
                                             CoordinateSystem coordinates,
                                             GoalAbility ability,
                                             const std::string& field) {
  if (absl::Status s = CheckAbility(goal, ability, field); !s.ok()) return s;
  const CoordinateTransform t = TransformFor(coordinates);
  LocomotionGoal out;
  out.stop_on_arrival = goal.stop_on_arrival();
  const double radius = goal.arrival_radius_metres();
  if (!(radius >= 0 && radius <= kMaxArrivalRadiusMetres)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".arrival_radius_metres = ", radius, "; must be in [0, ",
        kMaxArrivalRadiusMetres, "] (0: 0.25)"));
  }
  if (radius > 0) out.arrival_radius = radius;
  const double turn = goal.max_turn_degrees_per_second();
  if (!(turn >= 0 && turn <= kMaxTurnDegreesPerSecond)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".max_turn_degrees_per_second = ", turn, "; must be in [0, ",
        kMaxTurnDegreesPerSecond, "] (0: 60)"));
  }
  out.max_turn_degrees_per_second = turn;
  switch (goal.target_case()) {
    case v1::LocomotionGoal::kWalkTo: {
      const v1::Vec3& p = goal.walk_to();
      const Vec3 native = ToNative(t, Vec3(p.x(), p.y(), p.z()));
      if (!Finite(p) || std::hypot(native.x(), native.z()) > kMaxGoalMetres) {
        return absl::InvalidArgumentError(absl::StrCat(
            field, ".walk_to = ", Describe(p), "; must be finite and within ",
            kMaxGoalMetres, " m of the origin on the ground"));
      }
      out.kind = LocomotionGoal::Kind::kWalkTo;
      out.x = native.x();
      out.z = native.z();
      return out;
    }
    case v1::LocomotionGoal::kWalkAlong: {
      const v1::Vec3& d = goal.walk_along();
      const Vec3 native = ToNative(t, Vec3(d.x(), d.y(), d.z()), true);
      if (!Finite(d) || !(std::hypot(native.x(), native.z()) > 1e-6)) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ".walk_along = ", Describe(d),
                         "; must be finite and non-zero on the ground plane"));
      }
      out.kind = LocomotionGoal::Kind::kWalkAlong;
      out.x = native.x();
      out.z = native.z();
      return out;
    }
    case v1::LocomotionGoal::kWalkOn:
      out.kind = LocomotionGoal::Kind::kFree;
      return out;
    case v1::LocomotionGoal::kStop:
      out.kind = LocomotionGoal::Kind::kStop;
      return out;
    case v1::LocomotionGoal::kStart:
      out.kind = LocomotionGoal::Kind::kStart;
      return out;
    case v1::LocomotionGoal::TARGET_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      field, " sets none of walk_to, walk_along, walk_on, stop or start"));
}

absl::StatusOr<GoalChange> GoalChangeFromProto(const v1::GoalUpdate& update,
                                               CoordinateSystem coordinates,
                                               GoalAbility ability) {
  absl::StatusOr<LocomotionGoal> goal =
      GoalFromProto(update.goal(), coordinates, ability, "goal.goal");
  if (!goal.ok()) return goal.status();
  return GoalChange{*goal, update.at_frame()};
}

absl::Status BakeGoalsFromProto(const v1::BakeRequest& request,
                                CoordinateSystem coordinates,
                                GoalAbility ability, double fps,
                                std::vector<BakeGoalKey>* out) {
  double previous = 0;
  for (int k = 0; k < request.goals_size(); ++k) {
    const v1::GoalKey& key = request.goals(k);
    const std::string field = absl::StrCat("goals[", k, "]");
    const double time = key.time_seconds();
    if (!std::isfinite(time) || time < previous) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".time_seconds = ", time,
          "; must be finite, >= 0 and not before the previous goal's"));
    }
    previous = time;
    absl::StatusOr<LocomotionGoal> goal = GoalFromProto(
        key.goal(), coordinates, ability, absl::StrCat(field, ".goal"));
    if (!goal.ok()) return goal.status();
    // Clamped before the cast, as style keys: a goal beyond any clip never
    // applies.
    const int64_t frame =
        static_cast<int64_t>(std::ceil(std::min(time * fps, 1e15) - 1e-6));
    out->push_back(BakeGoalKey{frame, *goal});
  }
  return absl::OkStatus();
}

}  // namespace stylemotion::server
