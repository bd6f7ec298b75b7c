// The one thread that owns every live session (style guide section 5).
// Reactors reach it only through Post*-style calls onto a locked command
// queue; results go to each session's Outbox. Each pass takes the queued
// commands, steps the due sessions of each model as batches split into shards
// over the generation threads (one BatchStepper per thread and model), then
// sleeps until the next due time or command. With lookahead, real-time frames
// are generated ahead and released on time by the FramePacer. The loop, the
// shards, determinism and lookahead: docs/design/scheduler.md.
#ifndef STYLEMOTION_SERVER_SCHEDULER_H_
#define STYLEMOTION_SERVER_SCHEDULER_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "models/generate/batch_stepper.h"
#include "server/admission.h"
#include "server/frame_pacer.h"
#include "server/latency_histogram.h"
#include "server/monotonic_clock.h"
#include "server/outbox.h"
#include "server/session.h"
#include "server/shard_split.h"
#include "server/types.h"
#include "server/worker_pool.h"

namespace stylemotion::server {

struct SchedulerOptions {
  int max_sessions = 64;
  uint64_t max_frames_per_session = 30 * 3600;  // an hour at 30 fps
  absl::Duration idle_timeout = absl::Seconds(60);
  // A stream that sends no `open` this long after it started is ended.
  absl::Duration open_timeout = absl::Seconds(5);
  // Admission by headroom (admission.h): the fraction of the tick real-time
  // sessions' steps may take; 0: off.
  double admission_target = 0;
  absl::Duration tick =
      absl::Seconds(1.0 / 30);  // grid for real-time schedules
  int generation_threads = 1;   // shards per model and tick, >= 1
  int lookahead_frames = 0;  // generate real-time frames up to K periods early
  // Whether the server still hosts a model (a reload may retire one). Each
  // shard keeps a BatchStepper per model it has stepped, holding the model;
  // one for a model that is not hosted and that no session uses any more is
  // dropped, so a retired model's memory is freed. Called on the scheduler
  // thread; null: every model stays hosted.
  std::function<bool(const StyleModel*)> model_hosted;
};

// How sessions end when the scheduler stops (UNAVAILABLE).
inline constexpr char kSchedulerShuttingDown[] =
    "server shutting down; to resume, open the session on another server "
    "with the last frames received as Seed.frames (Seed.continue_frames)";

struct SchedulerStats {
  int active_sessions = 0;
  int64_t sessions_admitted = 0;
  int64_t sessions_refused = 0;           // at the session cap or for headroom
  int64_t sessions_refused_headroom = 0;  // of those, for headroom
  // The fraction of the tick the real-time sessions' steps take by the
  // latest measurement, and the admission target (0: off).
  double tick_fraction = 0;
  double admission_target = 0;
  int64_t passes = 0;
  int64_t batches = 0;           // shards stepped (one BatchStepper::Step each)
  int64_t frames_generated = 0;  // over all sessions
  absl::Duration generation_time;    // elapsed time of the ticks' steps
  absl::Duration max_wake_lateness;  // how late the loop woke for a deadline
  int max_outbox_depth = 0;          // over all sessions so far
  // Of the sessions that have ended (counted at their end):
  int64_t events_dropped = 0;    // events that found the event budget full
  int64_t frames_held_back = 0;  // frame periods held back for slow readers
  // Elapsed time of each pass's step (all its shards), one observation a pass
  // that stepped anything.
  LatencyHistogram::Snapshot step_seconds;
  TenantModelStats by_tenant_model;
};

class Scheduler {
 public:
  explicit Scheduler(const SchedulerOptions& options);
  ~Scheduler();  // Stop()

  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  void Start() ABSL_LOCKS_EXCLUDED(mu_);
  // Refuses new sessions, ends every open one with UNAVAILABLE "server shutting
  // down" and joins the thread. Idempotent.
  void Stop() ABSL_LOCKS_EXCLUDED(mu_);

  // A fresh, unique session id. Thread-safe.
  std::string NewSessionId();

  // Commands (thread-safe, never block for long). Commands for an unknown or
  // ended session are ignored.
  //
  // A stream that has not sent `open` yet: it is ended like an idle session
  // (DEADLINE_EXCEEDED) if `open` does not come within the idle timeout, and
  // with UNAVAILABLE at shutdown. Open or Cancel for `id` forgets it.
  void AwaitOpen(const std::string& id, std::shared_ptr<Outbox> outbox)
      ABSL_LOCKS_EXCLUDED(mu_);
  void Open(const std::string& id, std::shared_ptr<Outbox> outbox,
            SessionConfig config) ABSL_LOCKS_EXCLUDED(mu_);
  // Crowds (crowd.h): a character on stream `stream_id`'s outbox, as session
  // StreamCharacters::SessionId(stream_id, config.character_id). Refusals
  // (the server's limit, a bad seed, a stream that has ended) are a
  // KIND_CHARACTER_REJECTED event; the character's end is a
  // KIND_CHARACTER_ENDED event, and the stream's end ends its characters.
  // Cancel(its session id) removes it.
  void AddCharacter(const std::string& stream_id,
                    std::shared_ptr<Outbox> outbox, SessionConfig config)
      ABSL_LOCKS_EXCLUDED(mu_);
  void UpdateStyle(const std::string& id, StyleChange change)
      ABSL_LOCKS_EXCLUDED(mu_);
  // A goal, or why the client's goal was refused (told to the client as a
  // KIND_GOAL_REJECTED event; the session goes on).
  void UpdateGoal(const std::string& id, absl::StatusOr<GoalChange> change)
      ABSL_LOCKS_EXCLUDED(mu_);
  void Control(const std::string& id, ControlAction action)
      ABSL_LOCKS_EXCLUDED(mu_);
  void HalfClose(const std::string& id) ABSL_LOCKS_EXCLUDED(mu_);
  // Goes to the front of the queue and drops the session's pending commands;
  // the scheduler releases the slot and logs `reason`.
  void Cancel(const std::string& id, std::string reason)
      ABSL_LOCKS_EXCLUDED(mu_);
  // Makes the loop run a pass now (a fast session's outbox got room).
  void Wake() ABSL_LOCKS_EXCLUDED(mu_);
  // The hosted models changed (SchedulerOptions::model_hosted): drops the
  // steppers of models that are no longer hosted and have no session.
  void ModelsChanged() ABSL_LOCKS_EXCLUDED(mu_);
  // Tells every open session (crowd characters too) with a KIND_DRAINING
  // event that it ends within `left`.
  void AnnounceDrain(absl::Duration left) ABSL_LOCKS_EXCLUDED(mu_);

  int active_sessions() const { return active_sessions_.load(); }
  SchedulerStats stats() const ABSL_LOCKS_EXCLUDED(stats_mu_);

 private:
  struct AwaitOpenCommand {
    std::string id;
    std::shared_ptr<Outbox> outbox;
  };
  struct OpenCommand {
    std::string id;
    std::shared_ptr<Outbox> outbox;
    SessionConfig config;
    std::string stream_id;  // a character's stream; empty for a stream's own
  };
  struct StyleCommand {
    std::string id;
    StyleChange change;
  };
  struct GoalCommand {
    std::string id;
    absl::StatusOr<GoalChange> change;
  };
  struct ControlCommand {
    std::string id;
    ControlAction action;
  };
  struct HalfCloseCommand {
    std::string id;
  };
  struct CancelCommand {
    std::string id;
    std::string reason;
  };
  struct ModelsChangedCommand {
    std::string id;  // empty: no session's, so Cancel never drops it
  };
  struct DrainCommand {
    std::string id;  // empty, as ModelsChangedCommand's
    absl::Duration left;
  };
  // Cancels go to cancels_, not here (they are handled first in a pass).
  using Command = std::variant<AwaitOpenCommand, OpenCommand, StyleCommand,
                               GoalCommand, ControlCommand, HalfCloseCommand,
                               ModelsChangedCommand, DrainCommand>;
  using SessionMap = std::map<std::string, std::unique_ptr<Session>>;

  void Post(Command command) ABSL_LOCKS_EXCLUDED(mu_);
  void PushLocked(Command command) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  bool HasWork() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return !commands_.empty() || !cancels_.empty() || stopping_ || woken_;
  }
  // The commands a pass takes: the cancels, then the others that no cancel
  // made moot.
  struct TakenCommands {
    std::vector<CancelCommand> cancels;
    std::deque<Command> commands;
  };
  TakenCommands TakeCommandsLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void Loop();
  // Loop-thread helpers.
  void Handle(AwaitOpenCommand& command, absl::Time now);
  void Handle(OpenCommand& command, absl::Time now);
  void Handle(StyleCommand& command, absl::Time now);
  void Handle(GoalCommand& command, absl::Time now);
  void Handle(ControlCommand& command, absl::Time now);
  void Handle(HalfCloseCommand& command, absl::Time now);
  void Handle(CancelCommand& command, absl::Time now);
  void Handle(ModelsChangedCommand& command, absl::Time now);
  void Handle(DrainCommand& command, absl::Time now);
  // Drops every shard's stepper for `model` if it is not hosted and no
  // session uses it. Between passes only (the shard threads are idle).
  void DropStepperIfRetired(const StyleModel* model);
  // Steps every ready session; returns whether a fast session can take more at
  // once.
  bool RunPass(absl::Time now);
  // Shard thread `thread`: steps each of its ranges of ready_ (sessions of one
  // model) as one BatchStepper batch (models/generate/batch_stepper.h), then
  // hands each session its frame.
  void StepShard(int thread);
  void CheckIdle(absl::Time now);
  // Ends every stream still waiting for `open` with `status`.
  void EndAwaitingOpen(const absl::Status& status);
  // Removes the session, asks its outbox to finish (a character: tells its
  // end instead) and logs the end line. A stream's own session's characters
  // see the finished outbox and are released in the next release loop.
  void Release(SessionMap::iterator it, const absl::Status& status, bool drain,
               const std::string& how, absl::Time now);
  // Why a character was not admitted, told on its stream.
  // A session's step cost (admission.h), and the real-time sessions' total.
  static double StepCost(Session& session);
  double RealTimeLoad();
  // Whether `session` fits in the tick's headroom; refuses it (a status with
  // a retry hint, or a character's rejection) if not.
  bool AdmitByHeadroom(OpenCommand& command, Session& session);
  void RejectCharacter(OpenCommand& command, const absl::Status& why);
  // Admits `session` (created for `command`) and logs it.
  void Admit(OpenCommand& command, std::unique_ptr<Session> session,
             uint64_t frame_limit);
  absl::Time NextGridTime(absl::Time now) const;
  absl::Time NextDeadline(absl::Time now) const;
  void NoteOutboxDepth(int depth) ABSL_LOCKS_EXCLUDED(stats_mu_);

  const SchedulerOptions options_;
  const absl::Time epoch_;
  const uint64_t id_salt_;
  std::atomic<uint64_t> next_id_{1};

  mutable absl::Mutex mu_;
  MonotonicCondVar work_;  // notified whenever HasWork() may have turned true
  std::deque<Command> commands_ ABSL_GUARDED_BY(mu_);
  // Cancels, handled before the commands of their pass. A cancel makes its
  // session's commands posted before it moot: cancel_marks_[id] is how many
  // commands had been posted then. (Marks, not a scan of commands_: a flood
  // of streams that come and go would make each cancel scan all the others'.)
  std::vector<CancelCommand> cancels_ ABSL_GUARDED_BY(mu_);
  absl::flat_hash_map<std::string, uint64_t> cancel_marks_ ABSL_GUARDED_BY(mu_);
  uint64_t commands_posted_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t commands_taken_ ABSL_GUARDED_BY(mu_) = 0;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  bool stopped_ ABSL_GUARDED_BY(mu_) =
      false;  // the loop has ended its sessions
  bool woken_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;

  // What one generation thread owns. Its steppers (one per model, created
  // by the thread at the model's first shard with room for the largest shard:
  // ceil(max_sessions / threads) sessions of num_styles paths each; they hold
  // the model) and batch vectors are touched only by that thread during a
  // pass; `ranges` ([begin, end) in ready_) is written by the loop thread
  // before the tick, and a retired model's steppers are erased by the loop
  // thread between passes.
  struct ShardState {
    std::map<const StyleModel*, std::unique_ptr<BatchStepper>> steppers;
    std::vector<Generator*> generators;
    std::vector<GeneratedFrame*> frames;
    std::vector<std::pair<int, int>> ranges;
  };

  // Loop thread only (and shard threads during ShardPool::Run).
  SessionMap sessions_;
  // Streams that have not sent `open` yet (AwaitOpen).
  std::map<std::string, std::shared_ptr<Outbox>> awaiting_open_;
  // Per tick, reserved to max_sessions: the ready sessions grouped by model.
  std::vector<Session*> candidates_, ready_;
  std::vector<int> row_weights_;  // per ready session of one model: its rows
  std::vector<int> shard_ends_;   // per thread (shard_split.h)
  std::vector<const StyleModel*> models_;
  std::vector<ShardState> shards_;  // one per generation thread
  std::unique_ptr<ShardPool> pool_;
  FramePacer pacer_;  // releases frames generated ahead (lookahead)
  absl::Time last_idle_check_ = absl::InfinitePast();
  Admission admission_;  // loop thread only

  std::atomic<int> active_sessions_{0};
  mutable absl::Mutex stats_mu_;
  SchedulerStats stats_ ABSL_GUARDED_BY(stats_mu_);
  LatencyHistogram step_histogram_;  // lock-free; read into stats()
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_SCHEDULER_H_
