#include "client/update_log.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace stylemotion::client {
namespace {

// Past this many entries, FrameReceived drops the superseded ones.
constexpr size_t kPruneAbove = 32;

}  // namespace

void UpdateLog::Sent(const SessionUpdate& update) {
  entries_.push_back(Entry{update, std::nullopt, false, false});
}

void UpdateLog::Resent(const SessionUpdate& update, uint64_t first_frame) {
  entries_.push_back(
      Entry{update, std::max(update.at_frame, first_frame), false, false});
}

UpdateLog::Entry* UpdateLog::Unanswered(SessionUpdate::Kind kind) {
  for (Entry& entry : entries_) {
    if (entry.update.kind == kind && !entry.applies_from.has_value() &&
        !entry.rejected) {
      return &entry;
    }
  }
  return nullptr;
}

void UpdateLog::StyleApplied(uint64_t from_frame) {
  if (Entry* entry = Unanswered(SessionUpdate::Kind::kStyle)) {
    entry->applies_from = from_frame;
  }
}

void UpdateLog::GoalAccepted(uint64_t from_frame) {
  if (Entry* entry = Unanswered(SessionUpdate::Kind::kGoal)) {
    entry->applies_from = from_frame;
  }
}

void UpdateLog::GoalRejected() {
  if (Entry* entry = Unanswered(SessionUpdate::Kind::kGoal)) {
    entry->rejected = true;
  }
}

int UpdateLog::InEffect(SessionUpdate::Kind kind, uint64_t frame) const {
  int latest = -1;
  for (int i = 0; i < static_cast<int>(entries_.size()); ++i) {
    const Entry& entry = entries_[i];
    if (entry.update.kind != kind || entry.rejected ||
        !entry.applies_from.has_value() || *entry.applies_from >= frame) {
      continue;
    }
    // Updates for the same frame apply in the order sent, the last winning.
    if (latest < 0 || *entry.applies_from >= *entries_[latest].applies_from) {
      latest = i;
    }
  }
  return latest;
}

void UpdateLog::FrameReceived(uint64_t frame, bool arrived) {
  if (arrived) {
    const int goal = InEffect(SessionUpdate::Kind::kGoal, frame + 1);
    if (goal >= 0) entries_[goal].arrived = true;
  }
  if (entries_.size() <= kPruneAbove) return;
  // Drop what the updates in effect superseded: sent before them and applied
  // no later.
  const int style = InEffect(SessionUpdate::Kind::kStyle, frame + 1);
  const int goal = InEffect(SessionUpdate::Kind::kGoal, frame + 1);
  std::deque<Entry> kept;
  for (int i = 0; i < static_cast<int>(entries_.size()); ++i) {
    const Entry& entry = entries_[i];
    const int current =
        entry.update.kind == SessionUpdate::Kind::kStyle ? style : goal;
    const bool superseded =
        entry.rejected ||
        (current >= 0 && i < current && entry.applies_from.has_value() &&
         *entry.applies_from <= *entries_[current].applies_from);
    if (!superseded) kept.push_back(entry);
  }
  entries_ = std::move(kept);
}

void UpdateLog::PlanStyle(uint64_t next_frame, double fps,
                          std::vector<SessionUpdate>* plan) const {
  const int index = InEffect(SessionUpdate::Kind::kStyle, next_frame);
  if (index < 0) return;
  const Entry& current = entries_[index];
  const SessionUpdate& update = current.update;
  const double end_frame = static_cast<double>(*current.applies_from) +
                           update.transition_seconds * fps;
  // The opening style is the last frame's; what is left of a transition
  // goes on from there.
  if (end_frame > static_cast<double>(next_frame)) {
    SessionUpdate rest = update;
    rest.at_frame = 0;
    rest.transition_seconds =
        (end_frame - static_cast<double>(next_frame)) / fps;
    plan->push_back(std::move(rest));
  }
}

void UpdateLog::PlanGoal(uint64_t next_frame,
                         std::vector<SessionUpdate>* plan) const {
  const int index = InEffect(SessionUpdate::Kind::kGoal, next_frame);
  if (index < 0) return;
  const Entry& current = entries_[index];
  const v1::LocomotionGoal& goal = current.update.goal;
  SessionUpdate again = current.update;
  again.at_frame = 0;
  switch (goal.target_case()) {
    case v1::LocomotionGoal::kWalkTo:
      if (!current.arrived) {
        plan->push_back(std::move(again));
      } else if (goal.stop_on_arrival()) {  // it stands at the point
        again.goal.Clear();
        again.goal.set_stop(true);
        plan->push_back(std::move(again));
      }
      return;  // arrived without a stop: it walks on, as a new session does
    case v1::LocomotionGoal::kWalkAlong:
    case v1::LocomotionGoal::kStop:
      plan->push_back(std::move(again));
      return;
    default:  // walk_on, start: a new session walks, heading held
      return;
  }
}

std::vector<SessionUpdate> UpdateLog::PlanResume(uint64_t next_frame,
                                                 double fps) {
  std::vector<SessionUpdate> plan;
  PlanStyle(next_frame, fps, &plan);
  PlanGoal(next_frame, &plan);
  for (const Entry& entry : entries_) {
    if (entry.rejected) continue;
    if (entry.applies_from.has_value()) {
      if (*entry.applies_from < next_frame) continue;  // in effect or past
      SessionUpdate later = entry.update;
      later.at_frame = *entry.applies_from;
      plan.push_back(std::move(later));
    } else {
      // Not answered: as sent (timed, or at once if its frame has passed).
      SessionUpdate again = entry.update;
      if (again.at_frame < next_frame) again.at_frame = 0;
      plan.push_back(std::move(again));
    }
  }
  entries_.clear();
  return plan;
}

}  // namespace stylemotion::client
