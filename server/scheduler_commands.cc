// The Scheduler's entry points for other threads (scheduler.h): each posts a
// command for the loop thread, which handles it between passes
// (scheduler.cc).
#include <string>
#include <utility>

#include "server/crowd.h"
#include "server/scheduler.h"

namespace stylemotion::server {

void Scheduler::Open(const std::string& id, std::shared_ptr<Outbox> outbox,
                     SessionConfig config) {
  {
    absl::MutexLock lock(&mu_);
    if (!stopping_) {
      PushLocked(OpenCommand{id, outbox, std::move(config), ""});
      work_.Notify();
      return;
    }
  }
  outbox->RequestFinish(absl::UnavailableError(kSchedulerShuttingDown), false);
}

void Scheduler::AddCharacter(const std::string& stream_id,
                             std::shared_ptr<Outbox> outbox,
                             SessionConfig config) {
  std::string id = StreamCharacters::SessionId(stream_id, config.character_id);
  Post(OpenCommand{std::move(id), std::move(outbox), std::move(config),
                   stream_id});
}

void Scheduler::UpdateStyle(const std::string& id, StyleChange change) {
  Post(StyleCommand{id, std::move(change)});
}

void Scheduler::UpdateGoal(const std::string& id,
                           absl::StatusOr<GoalChange> change) {
  Post(GoalCommand{id, std::move(change)});
}

void Scheduler::Control(const std::string& id, ControlAction action) {
  Post(ControlCommand{id, action});
}

void Scheduler::HalfClose(const std::string& id) { Post(HalfCloseCommand{id}); }

void Scheduler::ModelsChanged() { Post(ModelsChangedCommand{}); }

void Scheduler::AnnounceDrain(absl::Duration left) {
  Post(DrainCommand{"", left});
}

void Scheduler::Cancel(const std::string& id, std::string reason) {
  absl::MutexLock lock(&mu_);
  // Pending commands of a cancelled session are moot; an open among them must
  // not admit it after the cancel.
  cancel_marks_[id] = commands_posted_;
  cancels_.push_back(CancelCommand{id, std::move(reason)});
  work_.Notify();
}

void Scheduler::Wake() {
  absl::MutexLock lock(&mu_);
  woken_ = true;
  work_.Notify();
}

}  // namespace stylemotion::server
