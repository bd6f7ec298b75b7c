#include "client/resumable_session.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"

namespace stylemotion::client {
namespace {

// Frames kept for the next server's seed (a model needs its
// ModelInfo.seed_frames of them, a few dozen at most).
constexpr size_t kSeedFramesKept = 64;
constexpr size_t kMaxKeptEvents = 1024;
// Between rounds over every server while none starts the session.
constexpr absl::Duration kRoundPause = absl::Milliseconds(100);

// A server that failed this way may serve the session later or elsewhere.
bool WorthAnotherServer(absl::StatusCode code) {
  return code == absl::StatusCode::kUnavailable ||
         code == absl::StatusCode::kResourceExhausted ||
         code == absl::StatusCode::kDeadlineExceeded ||
         code == absl::StatusCode::kAborted;
}

StyleWeights WeightsOf(
    const google::protobuf::RepeatedPtrField<v1::StyleWeight>& style) {
  StyleWeights weights;
  for (const v1::StyleWeight& w : style) weights[w.style()] = w.weight();
  return weights;
}

}  // namespace

ResumableSession::ResumableSession(Options options)
    : options_(std::move(options)) {
  for (const std::string& server : options_.servers) {
    clients_.push_back(
        std::make_unique<StyleMotionClient>(server, options_.client));
  }
}

absl::StatusOr<std::unique_ptr<ResumableSession>> ResumableSession::Open(
    Options options) {
  if (options.servers.empty()) {
    return absl::InvalidArgumentError("servers is empty; name at least one");
  }
  if (options.session.on_frame) {
    return absl::InvalidArgumentError(
        "session.on_frame is set; a ResumableSession is pull mode "
        "(NextFrame)");
  }
  if (absl::Status s = Validate(options.session); !s.ok()) return s;
  std::unique_ptr<ResumableSession> session(
      new ResumableSession(std::move(options)));
  LiveSession::Options first;
  {
    absl::MutexLock lock(&session->mu_);
    first = session->StreamOptions(/*resume=*/false);
  }
  absl::StatusOr<Stream> stream =
      session->OpenSomewhere(0, std::move(first), 0, {});
  if (!stream.ok()) return stream.status();
  session->first_started_ = stream->started;
  session->frame_limit_ = stream->started.frame_limit();
  absl::StatusOr<std::vector<v1::ModelInfo>> models =
      session->clients_[stream->server]->ListModels();
  if (models.ok()) {
    for (const v1::ModelInfo& model : *models) {
      if (model.id() == stream->started.model_id()) {
        session->seed_needed_ = model.seed_frames();
      }
    }
  }
  absl::MutexLock lock(&session->mu_);
  session->current_ = std::move(*stream);
  return session;
}

ResumableSession::~ResumableSession() {
  std::vector<std::unique_ptr<LiveSession>> lives;
  {
    absl::MutexLock lock(&mu_);
    cancelled_ = true;
    lives = std::move(retired_);
    if (current_.live != nullptr) lives.push_back(std::move(current_.live));
  }
  // Outside mu_: a stream's callbacks take it until the stream has ended.
  for (auto& live : lives) live->Cancel();
  lives.clear();
}

LiveSession::Options ResumableSession::StreamOptions(bool resume) {
  LiveSession::Options session = options_.session;
  session.include_exp_map = true;  // the frames are the next seed
  if (!resume) {
    // The open's goal is answered like an update (KIND_GOAL_ACCEPTED).
    if (session.goal.has_value()) {
      log_.Sent({SessionUpdate::Kind::kGoal, {}, 0, *session.goal, 0});
    }
    return session;
  }
  // The motion so far goes on; the goal comes with the plan.
  session.goal.reset();
  if (!last_style_.empty()) session.style = WeightsOf(last_style_);
  if (seed_.size() >= static_cast<size_t>(std::max(seed_needed_, 2))) {
    session.seed_frames.assign(seed_.begin(), seed_.end());
    session.continue_seed_frames = true;
  }
  if (frame_limit_ > 0) session.frame_limit = frame_limit_ - next_index_;
  if (session.rng_seed.has_value()) *session.rng_seed += resumes_ + 1;
  return session;
}

absl::StatusOr<ResumableSession::Stream> ResumableSession::OpenSomewhere(
    int first_server, LiveSession::Options session, uint64_t first_index,
    const std::vector<SessionUpdate>& plan) {
  const int servers = static_cast<int>(clients_.size());
  const absl::Time deadline = absl::Now() + options_.resume_deadline;
  absl::Status last;
  for (int attempt = 0;; ++attempt) {
    const int server = (first_server + attempt) % servers;
    {
      // Each attempt is a generation: a refused one's events are ignored.
      absl::MutexLock lock(&mu_);
      const uint64_t generation = ++generation_;
      stream_first_index_ = first_index;
      plan_styles_unanswered_ = plan_goals_unanswered_ = 0;
      for (const SessionUpdate& update : plan) {
        ++(update.kind == SessionUpdate::Kind::kStyle ? plan_styles_unanswered_
                                                      : plan_goals_unanswered_);
      }
      session.on_event = [this, generation](const v1::SessionEvent& event) {
        OnEvent(generation, event);
      };
    }
    absl::StatusOr<std::unique_ptr<LiveSession>> live =
        clients_[server]->OpenSession(session);
    if (!live.ok()) return live.status();
    // Right behind the open, so they reach the server before its lookahead
    // has generated far.
    for (const SessionUpdate& update : plan) {
      SendTo(**live, first_index, update).IgnoreError();
    }
    absl::StatusOr<v1::SessionStarted> started =
        (*live)->WaitStarted(options_.open_timeout);
    if (started.ok()) {
      return Stream{std::move(*live), server, first_index, *started};
    }
    (*live)->Cancel();
    last = absl::Status(started.status().code(),
                        absl::StrCat(options_.servers[server], ": ",
                                     started.status().message()));
    if (!WorthAnotherServer(last.code()) || absl::Now() >= deadline) {
      return last;
    }
    if ((attempt + 1) % servers == 0) absl::SleepFor(kRoundPause);
  }
}

void ResumableSession::OnEvent(uint64_t generation, v1::SessionEvent event) {
  LiveSession* drain = nullptr;
  {
    absl::MutexLock lock(&mu_);
    if (generation != generation_) return;  // a stream already left
    event.set_frame_index(event.frame_index() + stream_first_index_);
    switch (event.kind()) {
      case v1::SessionEvent::KIND_STYLE_UPDATED:
        if (plan_styles_unanswered_ > 0) {  // a plan's: seen before
          --plan_styles_unanswered_;
          return;
        }
        log_.StyleApplied(event.frame_index());
        break;
      case v1::SessionEvent::KIND_GOAL_ACCEPTED:
      case v1::SessionEvent::KIND_GOAL_REJECTED:
        if (plan_goals_unanswered_ > 0) {
          --plan_goals_unanswered_;
          return;
        }
        if (event.kind() == v1::SessionEvent::KIND_GOAL_ACCEPTED) {
          log_.GoalAccepted(event.frame_index());
        } else {
          log_.GoalRejected();
        }
        break;
      case v1::SessionEvent::KIND_DRAINING:
        // Move now: the frames received so far seed the next server.
        draining_ = true;
        if (!switching_) drain = current_.live.get();
        break;
      default:
        break;
    }
    if (!options_.session.on_event) {
      events_.push_back(event);
      if (events_.size() > kMaxKeptEvents) events_.pop_front();
    }
  }
  if (drain != nullptr) drain->Cancel();  // allowed from its callback
  if (options_.session.on_event) options_.session.on_event(event);
}

bool ResumableSession::NextFrame(v1::Frame* frame, absl::Duration timeout) {
  const absl::Time deadline = absl::Now() + timeout;
  while (true) {
    LiveSession* live = nullptr;
    {
      absl::MutexLock lock(&mu_);
      if (done_) return false;
      live = current_.live.get();
    }
    if (live->NextFrame(
            frame, std::max(deadline - absl::Now(), absl::ZeroDuration()))) {
      Deliver(frame);
      return true;
    }
    if (!live->finished()) return false;  // timed out
    if (!Switch(live->Await())) return false;
  }
}

void ResumableSession::Deliver(v1::Frame* frame) {
  absl::MutexLock lock(&mu_);
  const uint64_t index = frame->index() + current_.first_index;
  frame->set_index(index);
  frame->set_time_seconds(static_cast<double>(index) / current_.started.fps());
  v1::PoseFrame pose;
  pose.mutable_channels()->CopyFrom(frame->exp_map());
  seed_.push_back(std::move(pose));
  if (seed_.size() > kSeedFramesKept) seed_.pop_front();
  if (!options_.session.include_exp_map) frame->clear_exp_map();
  log_.FrameReceived(index, frame->goal_arrived());
  last_style_ = frame->style();
  next_index_ = index + 1;
  ++frames_received_;
}

bool ResumableSession::Switch(const absl::Status& status) {
  LiveSession::Options session;
  std::vector<SessionUpdate> plan;
  int first_server = 0;
  uint64_t first_index = 0;
  {
    absl::MutexLock lock(&mu_);
    const bool lost =
        status.code() == absl::StatusCode::kUnavailable ||
        (draining_ && status.code() == absl::StatusCode::kCancelled);
    const bool more = frame_limit_ == 0 || next_index_ < frame_limit_;
    if (!lost || cancelled_ || closed_ || !more) {
      done_ = true;
      final_status_ = status;
      return false;
    }
    first_index = next_index_;
    plan = log_.PlanResume(first_index, current_.started.fps());
    for (const SessionUpdate& update : plan) log_.Resent(update, first_index);
    retired_.push_back(std::move(current_.live));
    first_server = (current_.server + 1) % static_cast<int>(clients_.size());
    draining_ = false;
    switching_ = true;
    session = StreamOptions(/*resume=*/true);
  }
  absl::StatusOr<Stream> stream =
      OpenSomewhere(first_server, std::move(session), first_index, plan);
  LiveSession* cancel = nullptr;
  {
    absl::MutexLock lock(&mu_);
    switching_ = false;
    if (!stream.ok()) {
      done_ = true;
      final_status_ = absl::Status(
          stream.status().code(),
          absl::StrCat("the session could not be resumed after '",
                       status.message(), "': ", stream.status().message()));
      return false;
    }
    current_ = std::move(*stream);
    ++resumes_;
    for (const SessionUpdate& update : held_) SendLocked(update).IgnoreError();
    held_.clear();
    if (paused_) current_.live->Pause().IgnoreError();
    if (draining_ || cancelled_) cancel = current_.live.get();
  }
  if (cancel != nullptr) cancel->Cancel();
  return true;
}

absl::Status ResumableSession::SendTo(LiveSession& live, uint64_t first_index,
                                      const SessionUpdate& update) {
  // A frame already past applies at once.
  const uint64_t at_frame =
      update.at_frame > first_index ? update.at_frame - first_index : 0;
  return update.kind == SessionUpdate::Kind::kStyle
             ? live.SetStyle(update.weights,
                             absl::Seconds(update.transition_seconds), at_frame)
             : live.SetGoal(update.goal, at_frame);
}

absl::Status ResumableSession::SendLocked(const SessionUpdate& update) {
  if (switching_) {
    held_.push_back(update);
    return absl::OkStatus();
  }
  absl::Status sent = SendTo(*current_.live, current_.first_index, update);
  // Logged unless it was refused for itself: one that found the stream ended
  // goes to the next server with the rest.
  if (sent.ok() || sent.code() == absl::StatusCode::kFailedPrecondition) {
    log_.Sent(update);
    return absl::OkStatus();
  }
  return sent;
}

absl::Status ResumableSession::SetStyle(const StyleWeights& weights,
                                        absl::Duration transition,
                                        uint64_t at_frame) {
  if (absl::Status s = ValidateStyleWeights(weights); !s.ok()) return s;
  absl::MutexLock lock(&mu_);
  if (done_ || closed_ || cancelled_) {
    return absl::FailedPreconditionError("the session has ended");
  }
  return SendLocked({SessionUpdate::Kind::kStyle,
                     weights,
                     absl::ToDoubleSeconds(transition),
                     {},
                     at_frame});
}

absl::Status ResumableSession::SetGoal(const v1::LocomotionGoal& goal,
                                       uint64_t at_frame) {
  if (goal.target_case() == v1::LocomotionGoal::TARGET_NOT_SET) {
    return absl::InvalidArgumentError("goal has no target");
  }
  absl::MutexLock lock(&mu_);
  if (done_ || closed_ || cancelled_) {
    return absl::FailedPreconditionError("the session has ended");
  }
  return SendLocked({SessionUpdate::Kind::kGoal, {}, 0, goal, at_frame});
}

absl::Status ResumableSession::Pause() {
  absl::MutexLock lock(&mu_);
  paused_ = true;
  if (switching_) return absl::OkStatus();
  return current_.live->Pause();
}

absl::Status ResumableSession::Resume() {
  absl::MutexLock lock(&mu_);
  paused_ = false;
  if (switching_) return absl::OkStatus();
  return current_.live->Resume();
}

absl::Status ResumableSession::Close() {
  absl::MutexLock lock(&mu_);
  closed_ = true;
  if (switching_) return absl::OkStatus();
  return current_.live->Close();
}

void ResumableSession::Cancel() {
  LiveSession* live = nullptr;
  {
    absl::MutexLock lock(&mu_);
    cancelled_ = true;
    if (!switching_ && !done_) live = current_.live.get();
  }
  if (live != nullptr) live->Cancel();
}

bool ResumableSession::finished() const {
  absl::MutexLock lock(&mu_);
  return done_;
}

absl::Status ResumableSession::Await() {
  absl::MutexLock lock(&mu_);
  mu_.Await(absl::Condition(&done_));
  return final_status_;
}

std::vector<v1::SessionEvent> ResumableSession::TakeEvents() {
  absl::MutexLock lock(&mu_);
  std::vector<v1::SessionEvent> events(events_.begin(), events_.end());
  events_.clear();
  return events;
}

uint64_t ResumableSession::frames_received() const {
  absl::MutexLock lock(&mu_);
  return frames_received_;
}

int ResumableSession::resumes() const {
  absl::MutexLock lock(&mu_);
  return resumes_;
}

std::string ResumableSession::server() const {
  absl::MutexLock lock(&mu_);
  return options_.servers[current_.server];
}

}  // namespace stylemotion::client
