// What a resumed session must be told to go on as the one it replaces
// (resumable_session.h). UpdateLog keeps every style and goal update sent to
// the current session, on the client's frame timeline, with the server's
// answers; at a switch it plans what to send the new session: the timed and
// unanswered updates still ahead, a style transition's remaining part and the
// goal in effect. Frame.style carries the weights in effect, so the opening
// style is the last frame's.
#ifndef STYLEMOTION_CLIENT_UPDATE_LOG_H_
#define STYLEMOTION_CLIENT_UPDATE_LOG_H_

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "client/style_schedule.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

// One style or goal update, as sent (and, in a plan, as to be sent again).
struct SessionUpdate {
  enum class Kind { kStyle, kGoal };
  Kind kind = Kind::kStyle;
  StyleWeights weights;           // kStyle
  double transition_seconds = 0;  // kStyle
  v1::LocomotionGoal goal;        // kGoal
  // The frame it applies from, on the client's timeline (0: the next frame).
  uint64_t at_frame = 0;
};

class UpdateLog {
 public:
  // An update sent to the current session. The server answers every update
  // of a kind in the order sent: KIND_STYLE_UPDATED, KIND_GOAL_ACCEPTED or
  // KIND_GOAL_REJECTED.
  void Sent(const SessionUpdate& update);
  // An update of a plan sent to the next session, logged as applying from
  // its at_frame, or `first_frame` (that session's first) when untimed: the
  // caller does not wait for its answer.
  void Resent(const SessionUpdate& update, uint64_t first_frame);
  // The answers (client frame indices).
  void StyleApplied(uint64_t from_frame);
  void GoalAccepted(uint64_t from_frame);
  void GoalRejected();
  // A frame was received (`arrived`: Frame.goal_arrived, the walk_to goal in
  // effect is reached). Updates applied before it and superseded are dropped.
  void FrameReceived(uint64_t frame, bool arrived);

  // At a switch, the new session's first frame being `next_frame`: the
  // updates to send it, in order (at_frame on the client's timeline, 0: at
  // once). `fps` times transitions. Clears the log: the plan's updates are
  // logged again as they are sent.
  std::vector<SessionUpdate> PlanResume(uint64_t next_frame, double fps);

 private:
  struct Entry {
    SessionUpdate update;
    std::optional<uint64_t> applies_from;  // from the answer
    bool rejected = false;
    bool arrived = false;
  };
  // The entry the next answer of `kind` is for.
  Entry* Unanswered(SessionUpdate::Kind kind);
  // The index of the latest entry of `kind` applied before `frame` (not
  // rejected), or -1.
  int InEffect(SessionUpdate::Kind kind, uint64_t frame) const;
  void PlanStyle(uint64_t next_frame, double fps,
                 std::vector<SessionUpdate>* plan) const;
  void PlanGoal(uint64_t next_frame, std::vector<SessionUpdate>* plan) const;

  std::deque<Entry> entries_;  // in the order sent
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_UPDATE_LOG_H_
