// Timed stops and starts as the CLI writes them: "--at T stop" and
// "--at T start" sit among the style keys (style_schedule.h) and are taken
// out before the style schedule is parsed. A stream sends each up to `lead`
// ahead as GoalUpdate.at_frame (the first frame at or after T, FrameOfKey); a
// bake sends them as BakeRequest.goals, so both stop on the same frame.
#ifndef STYLEMOTION_CLIENT_GOAL_SCHEDULE_H_
#define STYLEMOTION_CLIENT_GOAL_SCHEDULE_H_

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

namespace v1 = ::stylemotion::v1;

struct GoalKeyframe {
  absl::Duration at = absl::ZeroDuration();  // since the session start
  std::string name;                          // "stop" or "start"
  v1::LocomotionGoal goal;
};

// Moves every "--at T stop|start" ("--at=T stop" too) out of `tokens`, in
// their order; they must come in increasing time order. Other tokens stay.
absl::StatusOr<std::vector<GoalKeyframe>> TakeGoalKeys(
    std::vector<std::string>* tokens);

class ScheduledGoalSender {
 public:
  using SendFn = std::function<absl::Status(const v1::LocomotionGoal& goal,
                                            uint64_t at_frame)>;
  // `keys` must outlive the sender.
  ScheduledGoalSender(const std::vector<GoalKeyframe>& keys, double fps,
                      absl::Duration lead = absl::Seconds(1))
      : keys_(keys), fps_(fps), lead_(lead) {}

  // Per frame received: sends the keys due within `lead`; returns the keys
  // sent with their frames (for the caller to log), or the first send error.
  absl::StatusOr<std::vector<std::pair<const GoalKeyframe*, uint64_t>>> OnFrame(
      double frame_seconds, const SendFn& send);

 private:
  const std::vector<GoalKeyframe>& keys_;
  double fps_;
  absl::Duration lead_;
  size_t next_ = 0;
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_GOAL_SCHEDULE_H_
