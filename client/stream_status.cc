#include "client/stream_status.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/types.h"

namespace stylemotion::client {

std::string FormatFrameStyle(const v1::Frame& frame) {
  return absl::StrJoin(
      frame.style(), ",", [](std::string* out, const v1::StyleWeight& w) {
        absl::StrAppendFormat(out, "%s=%.2f", w.style(), w.weight());
      });
}

void PrintModelInfo(const v1::ModelInfo& model, const v1::ModelInfo* full) {
  std::vector<std::string> modes;
  for (int m : model.modes()) {
    modes.push_back(
        InterpolationModeToString(static_cast<v1::InterpolationMode>(m)));
  }
  std::vector<std::string> clips;
  for (const v1::SeedClipInfo& clip : model.seed_clips()) {
    clips.push_back(absl::StrCat(clip.name(), " (", clip.style(), ", ",
                                 clip.frames(), " frames)"));
  }
  std::printf("%s\n", model.id().c_str());
  std::printf("  kind:        %s\n", ModelKindToString(model.kind()));
  std::printf("  fps:         %g\n", model.fps());
  std::printf("  styles:      %s\n",
              absl::StrJoin(model.styles(), ", ").c_str());
  std::printf("  modes:       %s\n", absl::StrJoin(modes, ", ").c_str());
  std::printf("  seed clips:  %s\n", absl::StrJoin(clips, ", ").c_str());
  std::printf("  seed frames: %d, default Gibbs iterations: %d\n",
              model.seed_frames(), model.default_gibbs_iterations());
  if (full != nullptr) {
    std::printf("  skeleton:    %d joints, Euler order %s\n",
                full->skeleton().joints_size(),
                full->skeleton().euler_order().c_str());
  }
  if (!model.provenance().empty()) {
    std::printf("  provenance:  %s\n", model.provenance().c_str());
  }
}

void PrintStarted(const v1::SessionStarted& started, bool fast,
                  const StyleSchedule& schedule) {
  std::fprintf(
      stderr,
      "stylemotion: session %s: %s (%s, %g fps, %s, %s), rng seed %llu, %s\n",
      started.session_id().c_str(), started.model_id().c_str(),
      ModelKindToString(started.kind()), started.fps(),
      InterpolationModeToString(started.mode()), fast ? "fast" : "real time",
      static_cast<unsigned long long>(started.rng_seed()),
      started.frame_limit() > 0
          ? absl::StrCat(started.frame_limit(), " frames").c_str()
          : "until Ctrl-C");
  std::fprintf(stderr, "stylemotion: schedule %s\n",
               FormatStyleSchedule(schedule).c_str());
}

void LogSent(const ScheduledStyleSender::Sent& sent, StatusLine* status_line) {
  const StyleKeyframe& key = *sent.key;
  status_line->Log(absl::StrFormat(
      "stylemotion: %6.2fs (frame %d) style -> %s%s%s",
      absl::ToDoubleSeconds(key.at), sent.at_frame,
      FormatStyleWeights(key.weights),
      key.transition > absl::ZeroDuration()
          ? absl::StrCat(" over ", absl::FormatDuration(key.transition))
          : "",
      sent.status.ok()
          ? ""
          : absl::StrCat(" (not sent: ", sent.status.message(), ")")));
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
