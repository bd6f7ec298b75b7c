// A course of waypoints walked one after the other: the first is the session's
// opening goal, each frame with goal_arrived gives the next (frames, unlike
// events, are never dropped). The CLI's
// `stream --goto` uses it; so can any program that walks a path.
//
// Text form: "x,z;x,z;..." in the session's coordinates, the two ground-plane
// components: (x, z) for NATIVE and UNITY, (x, y) for UNREAL (Z up, cm). A
// last item "stop" stands the walk at the last point (LocomotionGoal.
// stop_on_arrival) instead of walking on.
#ifndef STYLEMOTION_CLIENT_WAYPOINT_COURSE_H_
#define STYLEMOTION_CLIENT_WAYPOINT_COURSE_H_

#include <optional>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

namespace v1 = ::stylemotion::v1;

class WaypointCourse {
 public:
  // Errors quote the offending point; at most 1000 points.
  static absl::StatusOr<WaypointCourse> Parse(absl::string_view text,
                                              v1::CoordinateSystem coordinates);

  // The goal to open the session with.
  v1::LocomotionGoal First() const { return GoalAt(0); }
  // On a frame: the next goal when it reached the current point
  // (std::nullopt otherwise, and after the last point).
  std::optional<v1::LocomotionGoal> OnFrame(const v1::Frame& frame);

  size_t size() const { return points_.size(); }
  size_t reached() const { return reached_; }
  bool done() const { return reached_ == points_.size(); }

 private:
  WaypointCourse(std::vector<std::pair<double, double>> points, bool z_up,
                 bool stop_at_end)
      : points_(std::move(points)), z_up_(z_up), stop_at_end_(stop_at_end) {}
  v1::LocomotionGoal GoalAt(size_t i) const;

  std::vector<std::pair<double, double>> points_;  // ground-plane pairs
  bool z_up_ = false;                              // UNREAL: (x, y)
  bool stop_at_end_ = false;
  size_t reached_ = 0;
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_WAYPOINT_COURSE_H_
