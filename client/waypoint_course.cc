#include "client/waypoint_course.h"

#include <cmath>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "client/locomotion_goals.h"

namespace stylemotion::client {
namespace {

constexpr size_t kMaxPoints = 1000;

}  // namespace

absl::StatusOr<WaypointCourse> WaypointCourse::Parse(
    absl::string_view text, v1::CoordinateSystem coordinates) {
  std::vector<std::pair<double, double>> points;
  bool stop_at_end = false;
  for (absl::string_view item : absl::StrSplit(text, ';', absl::SkipEmpty())) {
    if (stop_at_end) {
      return absl::InvalidArgumentError(
          "'stop' ends a course: it must be its last item");
    }
    if (absl::StripAsciiWhitespace(item) == "stop") {
      stop_at_end = true;
      continue;
    }
    const std::vector<absl::string_view> parts = absl::StrSplit(item, ',');
    double a = 0, b = 0;
    if (parts.size() != 2 ||
        !absl::SimpleAtod(absl::StripAsciiWhitespace(parts[0]), &a) ||
        !absl::SimpleAtod(absl::StripAsciiWhitespace(parts[1]), &b) ||
        !std::isfinite(a) || !std::isfinite(b)) {
      return absl::InvalidArgumentError(
          absl::StrCat("waypoint '", item,
                       "' is not two finite numbers 'x,z' (ground plane)"));
    }
    points.push_back({a, b});
  }
  if (points.empty()) {
    return absl::InvalidArgumentError(
        "no waypoints: give 'x,z' or 'x,z;x,z;...' (ground plane)");
  }
  if (points.size() > kMaxPoints) {
    return absl::InvalidArgumentError(absl::StrCat(
        points.size(), " waypoints; at most ", kMaxPoints, " per course"));
  }
  return WaypointCourse(std::move(points),
                        coordinates == v1::COORDINATE_SYSTEM_UNREAL,
                        stop_at_end);
}

v1::LocomotionGoal WaypointCourse::GoalAt(size_t i) const {
  const auto& [a, b] = points_[i];
  if (stop_at_end_ && i + 1 == points_.size()) {
    return z_up_ ? WalkToAndStop(a, b, 0) : WalkToAndStop(a, 0, b);
  }
  return z_up_ ? WalkTo(a, b, 0) : WalkTo(a, 0, b);
}

std::optional<v1::LocomotionGoal> WaypointCourse::OnFrame(
    const v1::Frame& frame) {
  if (!frame.goal_arrived() || done()) return std::nullopt;
  ++reached_;
  if (done()) return std::nullopt;
  return GoalAt(reached_);
}

}  // namespace stylemotion::client
