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

void SendGoalKeys(LiveSession& session, const v1::Frame& frame,
                  ScheduledGoalSender* sender, StatusLine* status_line) {
  auto sent = sender->OnFrame(
      frame.time_seconds(),
      [&session](const v1::LocomotionGoal& goal, uint64_t at_frame) {
        return session.SetGoal(goal, at_frame);
      });
  if (!sent.ok()) {
    session.Cancel();
    return;
  }
  for (const auto& [key, at_frame] : *sent) {
    status_line->Log(absl::StrFormat("stylemotion: %6.2fs (frame %d) %s",
                                     absl::ToDoubleSeconds(key->at), at_frame,
                                     key->name));
  }
}

// Logs goal events; walks the course on (the next point on each arrival).
void FollowCourse(LiveSession& session, const v1::Frame* frame,
                  std::optional<WaypointCourse>* course,
                  StatusLine* status_line) {
  for (const v1::SessionEvent& event : session.TakeEvents()) {
    if (event.kind() == v1::SessionEvent::KIND_GOAL_ARRIVED ||
        event.kind() == v1::SessionEvent::KIND_GOAL_REJECTED ||
        event.kind() == v1::SessionEvent::KIND_STOPPED ||
        event.kind() == v1::SessionEvent::KIND_STARTED) {
      status_line->Log(absl::StrFormat("stylemotion: frame %d: %s",
                                       event.frame_index(), event.message()));
    }
  }
  if (frame == nullptr || !course->has_value()) return;
  if (auto next = (*course)->OnFrame(*frame)) {
    if (!session.SetGoal(*next).ok()) session.Cancel();
  } else if ((*course)->done() && frame->goal_arrived()) {
    status_line->Log(absl::StrCat("stylemotion: course done, ",
                                  (*course)->size(), " points reached"));
  }
}

}  // namespace stylemotion::client
