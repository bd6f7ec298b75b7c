#include "server/scheduler.h"

#include <algorithm>
#include <utility>

#include "absl/random/random.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "common/log.h"
#include "server/conversions.h"
#include "server/crowd.h"
#include "server/session_log.h"

namespace stylemotion::server {
namespace {

constexpr absl::Duration kIdleCheckInterval = absl::Milliseconds(100);

std::string CodeName(const absl::Status& status) {
  return absl::StatusCodeToString(status.code());
}

uint64_t RandomU64() {
  absl::BitGen gen;
  return absl::Uniform<uint64_t>(gen);
}

}  // namespace

Scheduler::Scheduler(const SchedulerOptions& options)
    : options_(options),
      epoch_(MonotonicNow()),
      id_salt_(RandomU64()),
      admission_(options.tick, options.admission_target) {
  const int capacity = std::max(options_.max_sessions, 1);
  const int threads = std::max(options_.generation_threads, 1);
  candidates_.reserve(capacity);
  ready_.reserve(capacity);
  models_.reserve(capacity);
  shards_.resize(threads);
  shard_ends_.resize(threads);
  row_weights_.reserve(capacity);
  for (ShardState& shard : shards_) {
    shard.generators.reserve(capacity);
    shard.frames.reserve(capacity);
    shard.ranges.reserve(capacity);
  }
}

Scheduler::~Scheduler() { Stop(); }

void Scheduler::Start() {
  absl::MutexLock lock(&mu_);
  if (thread_.joinable() || stopping_) return;
  pool_ = std::make_unique<ShardPool>(static_cast<int>(shards_.size()));
  pacer_.Start();
  thread_ = std::thread([this] { Loop(); });
}

void Scheduler::Stop() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
  }
  work_.Notify();
  if (thread_.joinable()) thread_.join();
  pool_.reset();
  // Sessions that ended draining may still have frames held for a few ticks.
  pacer_.Stop();
  // Commands that arrived after the loop ended (or without a loop): refuse the
  // opens.
  std::deque<Command> left;
  {
    absl::MutexLock lock(&mu_);
    left = TakeCommandsLocked().commands;
    stopped_ = true;
  }
  for (Command& command : left) {
    if (auto* open = std::get_if<OpenCommand>(&command)) {
      open->outbox->RequestFinish(
          absl::UnavailableError(kSchedulerShuttingDown), false);
    } else if (auto* await = std::get_if<AwaitOpenCommand>(&command)) {
      await->outbox->RequestFinish(
          absl::UnavailableError(kSchedulerShuttingDown), false);
    }
  }
}

void Scheduler::AwaitOpen(const std::string& id,
                          std::shared_ptr<Outbox> outbox) {
  {
    absl::MutexLock lock(&mu_);
    if (!stopping_) {
      PushLocked(AwaitOpenCommand{id, outbox});
      work_.Notify();
      return;
    }
  }
  outbox->RequestFinish(absl::UnavailableError(kSchedulerShuttingDown), false);
}

std::string Scheduler::NewSessionId() {
  return absl::StrFormat("%08x-%d", static_cast<uint32_t>(id_salt_),
                         next_id_.fetch_add(1));
}

void Scheduler::Post(Command command) {
  absl::MutexLock lock(&mu_);
  PushLocked(std::move(command));
  work_.Notify();
}

void Scheduler::PushLocked(Command command) {
  commands_.push_back(std::move(command));
  ++commands_posted_;
}

Scheduler::TakenCommands Scheduler::TakeCommandsLocked() {
  TakenCommands taken;
  taken.cancels.swap(cancels_);
  uint64_t index = commands_taken_;
  for (Command& command : commands_) {
    const std::string& id = std::visit(
        [](const auto& c) -> const std::string& { return c.id; }, command);
    auto mark = cancel_marks_.find(id);
    const bool moot = mark != cancel_marks_.end() && index < mark->second;
    if (!moot) taken.commands.push_back(std::move(command));
    ++index;
  }
  commands_.clear();
  commands_taken_ = commands_posted_;
  cancel_marks_.clear();
  return taken;
}

SchedulerStats Scheduler::stats() const {
  absl::MutexLock lock(&stats_mu_);
  SchedulerStats stats = stats_;
  stats.active_sessions = active_sessions_.load();
  stats.step_seconds = step_histogram_.Read();
  stats.admission_target = options_.admission_target;
  return stats;
}

void Scheduler::NoteOutboxDepth(int depth) {
  absl::MutexLock lock(&stats_mu_);
  stats_.max_outbox_depth = std::max(stats_.max_outbox_depth, depth);
}

absl::Time Scheduler::NextGridTime(absl::Time now) const {
  if (options_.tick <= absl::ZeroDuration()) return now;
  return epoch_ + absl::Ceil(now - epoch_, options_.tick);
}

absl::Time Scheduler::NextDeadline(absl::Time now) const {
  absl::Time deadline = absl::InfiniteFuture();
  for (const auto& [id, session] : sessions_) {
    if (session->pacing() == Pacing::kRealTime) {
      deadline = std::min(deadline, session->NextDue(now));
    }
  }
  if (!sessions_.empty() || !awaiting_open_.empty()) {
    deadline = std::min(deadline, last_idle_check_ + kIdleCheckInterval);
  }
  return deadline;
}

void Scheduler::Loop() {
  bool run_now = false;
  absl::Time deadline = absl::InfiniteFuture();
  while (true) {
    TakenCommands taken;
    bool stopping = false;
    bool timed_out = false;
    {
      absl::MutexLock lock(&mu_);
      if (!run_now && !HasWork()) {
        if (deadline > MonotonicNow()) {
          timed_out = !work_.WaitUntil(mu_, deadline, [this] {
            mu_.AssertHeld();
            return HasWork();
          });
        } else {
          timed_out = true;
        }
      }
      taken = TakeCommandsLocked();
      stopping = stopping_;
      woken_ = false;
    }
    absl::Time now = MonotonicNow();
    {
      absl::MutexLock lock(&stats_mu_);
      ++stats_.passes;
      if (timed_out && deadline != absl::InfiniteFuture()) {
        stats_.max_wake_lateness =
            std::max(stats_.max_wake_lateness, now - deadline);
      }
    }
    std::deque<Command>& commands = taken.commands;
    if (stopping) {
      for (Command& command : commands) {
        if (auto* open = std::get_if<OpenCommand>(&command)) {
          open->outbox->RequestFinish(
              absl::UnavailableError(kSchedulerShuttingDown), false);
        } else if (auto* await = std::get_if<AwaitOpenCommand>(&command)) {
          await->outbox->RequestFinish(
              absl::UnavailableError(kSchedulerShuttingDown), false);
        }
      }
      EndAwaitingOpen(absl::UnavailableError(kSchedulerShuttingDown));
      while (!sessions_.empty()) {
        Release(sessions_.begin(),
                absl::UnavailableError(kSchedulerShuttingDown),
                /*drain=*/false, "server shutdown", now);
      }
      return;
    }
    for (CancelCommand& cancel : taken.cancels) Handle(cancel, now);
    for (Command& command : commands) {
      std::visit([this, now](auto& c) { Handle(c, now); }, command);
    }
    run_now = RunPass(now);
    now = MonotonicNow();
    if (now - last_idle_check_ >= kIdleCheckInterval) {
      CheckIdle(now);
      last_idle_check_ = now;
    }
    deadline = NextDeadline(now);
  }
}

void Scheduler::Handle(AwaitOpenCommand& command, absl::Time now) {
  if (command.outbox->finish_requested()) return;
  awaiting_open_.emplace(command.id, std::move(command.outbox));
}

void Scheduler::EndAwaitingOpen(const absl::Status& status) {
  for (auto& [id, outbox] : awaiting_open_)
    outbox->RequestFinish(status, false);
  awaiting_open_.clear();
}

void Scheduler::Handle(OpenCommand& command, absl::Time now) {
  awaiting_open_.erase(command.id);
  Outbox& outbox = *command.outbox;
  if (outbox.finish_requested()) return;  // the client left before admission
  const bool character = !command.stream_id.empty();
  if (character && sessions_.count(command.stream_id) == 0) {
    return RejectCharacter(command, absl::FailedPreconditionError(
                                        "the stream's own session has ended"));
  }
  if (sessions_.count(command.id) > 0) return;
  if (static_cast<int>(sessions_.size()) >= options_.max_sessions) {
    if (character) {
      return RejectCharacter(
          command, absl::ResourceExhaustedError(absl::StrCat(
                       "the server is at its limit of ", options_.max_sessions,
                       " sessions and characters (--max_sessions)")));
    }
    outbox.RequestFinish(
        absl::ResourceExhaustedError(absl::StrCat(
            "the server is at its limit of ", options_.max_sessions,
            " sessions (--max_sessions); retry later")),
        false);
    {
      absl::MutexLock lock(&stats_mu_);
      ++stats_.sessions_refused;
    }
    LogSessionWarning("session ", command.id, " refused: at the limit of ",
                      options_.max_sessions, " sessions");
    return;
  }
  SessionConfig& config = command.config;
  const uint64_t max_frames = options_.max_frames_per_session;
  const uint64_t frame_limit = config.frame_limit == 0
                                   ? max_frames
                                   : std::min(config.frame_limit, max_frames);
  if (!config.rng_seed_given) config.generator.rng_seed = RandomU64();
  absl::StatusOr<std::unique_ptr<Session>> session = Session::Create(
      command.id, std::move(config), command.outbox, frame_limit, now,
      NextGridTime(now), options_.lookahead_frames, &pacer_);
  if (session.ok() && !AdmitByHeadroom(command, **session)) return;
  if (!session.ok()) {
    if (character) return RejectCharacter(command, session.status());
    outbox.RequestFinish(session.status(), false);
    LogSessionWarning("session ", command.id,
                      " rejected: ", session.status().ToString());
    return;
  }
  Admit(command, *std::move(session), frame_limit);
}

double Scheduler::StepCost(Session& session) {
  const Generator& generator = session.generator();
  return static_cast<double>(generator.PathsNextStep()) *
         generator.gibbs_iterations();
}

double Scheduler::RealTimeLoad() {
  double load = 0;
  for (auto& [id, session] : sessions_) {
    if (session->pacing() == Pacing::kRealTime) load += StepCost(*session);
  }
  return load;
}

bool Scheduler::AdmitByHeadroom(OpenCommand& command, Session& session) {
  if (!admission_.enabled() || session.pacing() != Pacing::kRealTime)
    return true;
  const double load = RealTimeLoad();
  const double cost = StepCost(session);
  if (admission_.Admits(load, cost)) return true;
  absl::Status refused = absl::ResourceExhaustedError(absl::StrFormat(
      "no headroom: the sessions' steps take %.0f%% of the tick, %.0f%% with "
      "this one, over the %.0f%% admitted (--admission_target); retry in a "
      "few seconds or on another server",
      100 * admission_.TickFraction(load),
      100 * admission_.TickFraction(load + cost), 100 * admission_.target()));
  refused.SetPayload(kRetryAfterPayload, absl::Cord(kRetryAfterMs));
  {
    absl::MutexLock lock(&stats_mu_);
    ++stats_.sessions_refused_headroom;
  }
  if (!command.stream_id.empty()) {
    RejectCharacter(command, refused);  // counts it as refused
    return false;
  }
  command.outbox->RequestFinish(refused, false);
  {
    absl::MutexLock lock(&stats_mu_);
    ++stats_.sessions_refused;
  }
  LogSessionWarning("session ", command.id, " refused: ", refused.message());
  return false;
}

void Scheduler::RejectCharacter(OpenCommand& command, const absl::Status& why) {
  SessionNotice notice;
  notice.kind = SessionNotice::Kind::kCharacterRejected;
  notice.message =
      absl::StrCat(absl::StatusCodeToString(why.code()), ": ", why.message());
  v1::SessionResponse response;
  FillEvent(notice, response.mutable_event());
  response.mutable_event()->set_character_id(command.config.character_id);
  command.outbox->PushEvent(std::move(response));
  if (command.config.on_character_end) command.config.on_character_end();
  LogSessionWarning("character ", command.id, " rejected: ", why.ToString());
  if (why.code() == absl::StatusCode::kResourceExhausted) {
    absl::MutexLock lock(&stats_mu_);
    ++stats_.sessions_refused;
  }
}

void Scheduler::Admit(OpenCommand& command, std::unique_ptr<Session> session,
                      uint64_t frame_limit) {
  Outbox& outbox = *command.outbox;
  Session& s = *session;
  if (!command.stream_id.empty()) outbox.GrowFrameCapacity();
  if (s.pacing() == Pacing::kAsFastAsRead) outbox.SetOnRoom([this] { Wake(); });
  s.SendStarted();
  LogSessionInfo("session ", command.id, " opened: tenant=", s.config().tenant,
                 " peer=", s.config().peer, " model=", s.config().model_id,
                 " mode=", InterpolationModeToString(s.config().generator.mode),
                 " pacing=", PacingToString(s.pacing()), " coordinates=",
                 CoordinateSystemToString(s.config().frame.coordinates),
                 " frame_limit=", frame_limit,
                 " rng_seed=", s.config().generator.rng_seed);
  sessions_.emplace(command.id, std::move(session));
  active_sessions_.store(static_cast<int>(sessions_.size()));
  absl::MutexLock lock(&stats_mu_);
  ++stats_.sessions_admitted;
  s.counts = &stats_.by_tenant_model[{s.config().tenant, s.config().model_id}];
  ++s.counts->admitted;
  ++s.counts->active;
}

void Scheduler::Handle(StyleCommand& command, absl::Time now) {
  auto it = sessions_.find(command.id);
  if (it == sessions_.end()) return;
  if (absl::Status status = it->second->ApplyStyle(command.change);
      !status.ok()) {
    Release(it, status,
            /*drain=*/false, absl::StrCat("client error ", status.message()),
            now);
  }
}

void Scheduler::Handle(GoalCommand& command, absl::Time now) {
  auto it = sessions_.find(command.id);
  if (it == sessions_.end()) return;
  Session& session = *it->second;
  if (!command.change.ok()) {
    session.RejectGoal(command.change.status());
    return;
  }
  if (absl::Status status = session.ApplyGoal(*command.change); !status.ok()) {
    session.RejectGoal(status);
  }
}

void Scheduler::Handle(ControlCommand& command, absl::Time now) {
  auto it = sessions_.find(command.id);
  if (it == sessions_.end()) return;
  Session& session = *it->second;
  switch (command.action) {
    case ControlAction::kPause:
      session.Pause();
      break;
    case ControlAction::kResume:
      session.Resume(NextGridTime(now));
      break;
    case ControlAction::kClose:
      session.Close();
      Release(it, absl::OkStatus(), /*drain=*/true, "client close", now);
      break;
  }
}

void Scheduler::Handle(HalfCloseCommand& command, absl::Time now) {
  auto it = sessions_.find(command.id);
  if (it != sessions_.end()) it->second->NoteHalfClose();
}

void Scheduler::Handle(CancelCommand& command, absl::Time now) {
  awaiting_open_.erase(command.id);
  auto it = sessions_.find(command.id);
  if (it == sessions_.end()) return;
  Release(it, absl::CancelledError(command.reason),
          /*drain=*/false, command.reason, now);
}

bool Scheduler::RunPass(absl::Time now) {
  // Ready sessions grouped by model (models in order of first appearance,
  // sessions in id order within a model), without allocating.
  candidates_.clear();
  models_.clear();
  for (auto& [id, session] : sessions_) {
    if (!session->ReadyToStep(now)) continue;
    candidates_.push_back(session.get());
    const StyleModel* model = &session->model();
    if (std::find(models_.begin(), models_.end(), model) == models_.end())
      models_.push_back(model);
  }
  ready_.clear();
  for (ShardState& shard : shards_) shard.ranges.clear();
  const int threads = static_cast<int>(shards_.size());
  int used_threads = 0, batches = 0;
  for (const StyleModel* model : models_) {
    const int begin = static_cast<int>(ready_.size());
    for (Session* session : candidates_) {
      if (&session->model() == model) ready_.push_back(session);
    }
    // Contiguous shards of near-equal rows (shard_split.h), shard k on
    // thread k.
    const int n = static_cast<int>(ready_.size()) - begin;
    const int shards = std::min(threads, n);
    row_weights_.clear();
    for (int i = begin; i < begin + n; ++i)
      row_weights_.push_back(ready_[i]->generator().PathsNextStep());
    SplitByWeight(row_weights_, absl::MakeSpan(shard_ends_.data(), shards));
    for (int k = 0; k < shards; ++k) {
      shards_[k].ranges.emplace_back(begin + (k == 0 ? 0 : shard_ends_[k - 1]),
                                     begin + shard_ends_[k]);
    }
    used_threads = std::max(used_threads, shards);
    batches += shards;
  }
  if (used_threads > 0) {
    const absl::Time step_start = MonotonicNow();
    pool_->Run(used_threads, [this](int thread) { StepShard(thread); });
    const absl::Duration step_time = MonotonicNow() - step_start;
    step_histogram_.Observe(step_time);
    double cost = 0;
    for (Session* session : ready_) cost += StepCost(*session);
    admission_.ObserveStep(step_time, cost);
    const double tick_fraction = admission_.TickFraction(RealTimeLoad());
    absl::MutexLock lock(&stats_mu_);
    stats_.batches += batches;
    stats_.frames_generated += static_cast<int64_t>(ready_.size());
    for (Session* session : ready_) ++session->counts->frames;
    stats_.generation_time += step_time;
    stats_.tick_fraction = tick_fraction;
  }
  bool more = false;
  const absl::Time after = MonotonicNow();
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    auto next = std::next(it);
    Session& session = *it->second;
    if (session.state() == Session::State::kDone) {
      Release(it, absl::OkStatus(), /*drain=*/true, "frame limit", after);
    } else if (session.outbox().finish_requested()) {
      Release(it, absl::CancelledError("stream ended"),
              /*drain=*/false, "stream ended", after);
    } else if (session.pacing() == Pacing::kAsFastAsRead &&
               session.state() == Session::State::kGenerating &&
               session.outbox().FrameRoom() > 0) {
      more = true;
    }
    it = next;
  }
  return more;
}

void Scheduler::Handle(ModelsChangedCommand& command, absl::Time now) {
  std::vector<const StyleModel*> held;
  for (const ShardState& shard : shards_) {
    for (const auto& [model, stepper] : shard.steppers) {
      if (std::find(held.begin(), held.end(), model) == held.end())
        held.push_back(model);
    }
  }
  for (const StyleModel* model : held) DropStepperIfRetired(model);
}

void Scheduler::Handle(DrainCommand& command, absl::Time now) {
  for (const auto& [id, session] : sessions_)
    session->AnnounceDrain(command.left);
}

void Scheduler::DropStepperIfRetired(const StyleModel* model) {
  if (!options_.model_hosted || options_.model_hosted(model)) return;
  for (const auto& [id, session] : sessions_) {
    if (&session->model() == model) return;
  }
  for (ShardState& shard : shards_) shard.steppers.erase(model);
}

void Scheduler::StepShard(int thread) {
  ShardState& shard = shards_[thread];
  for (const auto& [begin, end] : shard.ranges) {
    const Session& first = *ready_[begin];
    std::unique_ptr<BatchStepper>& stepper = shard.steppers[&first.model()];
    if (stepper == nullptr) {
      const int threads = static_cast<int>(shards_.size());
      // Shards are balanced by rows, so one may hold many sessions of few
      // rows: room for every session, and for a thread's share of the most
      // rows plus one session's worth.
      const int sessions = std::max(options_.max_sessions, 1);
      const int styles = std::max(first.model().num_styles(), 1);
      stepper = std::make_unique<BatchStepper>(
          first.config().model, sessions,
          (sessions + threads - 1) / threads * styles + styles);
    }
    shard.generators.clear();
    shard.frames.clear();
    for (int i = begin; i < end; ++i) {
      shard.generators.push_back(&ready_[i]->generator());
      shard.frames.push_back(ready_[i]->frame_buffer());
    }
    stepper->Step(shard.generators, shard.frames);
    for (int i = begin; i < end; ++i) ready_[i]->FrameStepped();
  }
}

void Scheduler::CheckIdle(absl::Time now) {
  for (auto it = awaiting_open_.begin(); it != awaiting_open_.end();) {
    Outbox& outbox = *it->second;
    if (outbox.finish_requested()) {
      it = awaiting_open_.erase(it);
    } else if (now - outbox.last_activity() > options_.open_timeout) {
      outbox.RequestFinish(
          absl::DeadlineExceededError(absl::StrCat(
              "no `open` within ", absl::FormatDuration(options_.open_timeout),
              " (--open_timeout_seconds) of the stream's "
              "start; the first SessionRequest must be "
              "`open`")),
          false);
      it = awaiting_open_.erase(it);
    } else {
      ++it;
    }
  }
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    auto next = std::next(it);
    Outbox& outbox = it->second->outbox();
    NoteOutboxDepth(outbox.high_water());
    if (now - outbox.last_activity() > options_.idle_timeout) {
      // A paused session has nothing to send, so only the client can keep it.
      const bool paused = it->second->state() == Session::State::kPaused;
      const std::string timeout =
          absl::StrCat(absl::FormatDuration(options_.idle_timeout),
                       " (--idle_timeout_seconds)");
      Release(it,
              absl::DeadlineExceededError(
                  paused ? absl::StrCat("session idle: paused, and the client "
                                        "sent nothing for ",
                                        timeout,
                                        "; send PAUSE again to keep a paused "
                                        "session")
                         : absl::StrCat("session idle: the client sent nothing "
                                        "and read nothing for ",
                                        timeout)),
              /*drain=*/false, "idle timeout", now);
    }
    it = next;
  }
}

void Scheduler::Release(SessionMap::iterator it, const absl::Status& status,
                        bool drain, const std::string& how, absl::Time now) {
  Session& session = *it->second;
  Outbox& outbox = session.outbox();
  const std::string& character = session.config().character_id;
  if (character.empty()) {
    // Its characters end with it: the pass's release loop finds them with a
    // finished outbox (erasing them here would pull sessions out from under
    // the callers' loops).
    outbox.SetOnRoom(nullptr);
    outbox.RequestFinish(status, drain);
  } else {
    SessionNotice notice;
    notice.kind = SessionNotice::Kind::kCharacterEnded;
    notice.message = absl::StrCat(how, " (", CodeName(status), ")");
    notice.frame_index = session.frames_sent();
    v1::SessionResponse response;
    FillEvent(notice, response.mutable_event());
    response.mutable_event()->set_character_id(character);
    outbox.PushEvent(std::move(response));
    outbox.ShrinkFrameCapacity();
    if (session.config().on_character_end) session.config().on_character_end();
  }
  NoteOutboxDepth(outbox.high_water());
  {
    absl::MutexLock lock(&stats_mu_);
    stats_.events_dropped += outbox.events_dropped();
    stats_.frames_held_back += static_cast<int64_t>(session.frames_held_back());
    if (session.counts != nullptr) --session.counts->active;
  }
  LogSessionInfo("session ", session.id(), " ended (", how, ", ",
                 CodeName(status), "): tenant=", session.config().tenant, " ",
                 session.Summary(now));
  // Held past the erase: a session that never stepped has no stepper keeping
  // its model alive.
  const std::shared_ptr<const StyleModel> model = session.config().model;
  sessions_.erase(it);
  active_sessions_.store(static_cast<int>(sessions_.size()));
  DropStepperIfRetired(model.get());
}

}  // namespace stylemotion::server
