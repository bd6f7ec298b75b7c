#include "client/stream_status.h"

#include <algorithm>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace stylemotion::client {

std::string FormatFrameStyle(const v1::Frame& frame) {
  return absl::StrJoin(
      frame.style(), ",", [](std::string* out, const v1::StyleWeight& w) {
        absl::StrAppendFormat(out, "%s=%.2f", w.style(), w.weight());
      });
}

// Logs goal events; walks the course on (the next point on each arrival).
void FollowCourse(LiveSession& session, std::optional<WaypointCourse>* course,
                  StatusLine* status_line) {
  for (const v1::SessionEvent& event : session.TakeEvents()) {
    switch (event.kind()) {
      case v1::SessionEvent::KIND_GOAL_ARRIVED:
      case v1::SessionEvent::KIND_GOAL_REJECTED:
        status_line->Log(absl::StrFormat("stylemotion: frame %d: %s",
                                         event.frame_index(), event.message()));
        break;
      default:
        break;
    }
    if (!course->has_value()) continue;
    if (auto next = (*course)->OnEvent(event)) {
      if (!session.SetGoal(*next).ok()) session.Cancel();
    } else if ((*course)->done() &&
               event.kind() == v1::SessionEvent::KIND_GOAL_ARRIVED) {
      status_line->Log(absl::StrCat("stylemotion: course done, ",
                                    (*course)->size(), " points reached"));
    }
  }
}

}  // namespace stylemotion::client
