#include "server/session.h"

#include <algorithm>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "models/model/style_spec.h"
#include "server/conversions.h"
#include "server/frame_output.h"

namespace stylemotion::server {
namespace {

// Whether one more timed change (`field`: "style" or "goal") may wait for
// `at_frame`: before the frame limit, and room among the `waiting`.
absl::Status CheckTimed(const char* field, uint64_t at_frame,
                        uint64_t frame_limit, size_t waiting, int max) {
  if (at_frame >= frame_limit) {
    return absl::OutOfRangeError(absl::StrCat(
        field, ".at_frame: frame ", at_frame,
        " is at or past the session's frame limit of ", frame_limit,
        " frames (open.frame_limit, capped by --max_frames_per_session)"));
  }
  if (static_cast<int>(waiting) >= max) {
    return absl::ResourceExhaustedError(absl::StrCat(
        field, ".at_frame: ", max, " timed ", field,
        " updates are already waiting (the most a session may have); send "
        "the next once one has applied"));
  }
  return absl::OkStatus();
}

// After every waiting change for the same frame or an earlier one: those for
// one frame apply in the order sent.
template <typename Change>
void InsertTimed(const Change& change, std::vector<Change>* waiting) {
  const auto position = std::upper_bound(
      waiting->begin(), waiting->end(), change.at_frame,
      [](uint64_t frame, const Change& w) { return frame < w.at_frame; });
  waiting->insert(position, change);
}

std::string DescribeGoal(const LocomotionGoal& goal) {
  switch (goal.kind) {
    case LocomotionGoal::Kind::kWalkTo:
      return absl::StrFormat("walk to (%.2f, %.2f) within %.2f m (native)%s",
                             goal.x, goal.z, goal.arrival_radius,
                             goal.stop_on_arrival ? ", then stop" : "");
    case LocomotionGoal::Kind::kWalkAlong:
      return absl::StrFormat("walk along (%.2f, %.2f) (native)", goal.x,
                             goal.z);
    case LocomotionGoal::Kind::kStop:
      return "stop";
    case LocomotionGoal::Kind::kStart:
      return "start";
    case LocomotionGoal::Kind::kFree:
      break;
  }
  return "walk on";
}

}  // namespace

absl::StatusOr<std::unique_ptr<Session>> Session::Create(
    std::string id, SessionConfig config, std::shared_ptr<Outbox> outbox,
    uint64_t frame_limit, absl::Time now, absl::Time first_due,
    int lookahead_frames, FramePacer* pacer) {
  if (lookahead_frames < 0 || (lookahead_frames > 0 && pacer == nullptr)) {
    return absl::InternalError(absl::StrCat("open: lookahead of ",
                                            lookahead_frames,
                                            " frames needs a frame pacer"));
  }
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Create(config.model, config.generator);
  if (!generator.ok()) {
    return absl::Status(
        generator.status().code(),
        absl::StrCat("open: ", std::string(generator.status().message())));
  }
  std::unique_ptr<Session> session(
      new Session(std::move(id), std::move(config), std::move(outbox),
                  frame_limit, now, first_due, lookahead_frames, pacer));
  session->generator_ = *std::move(generator);
  if (session->config_.goal.has_value() &&
      !session->generator_->SetGoal(*session->config_.goal).ok()) {
    return absl::FailedPreconditionError(
        "open.goal: this session's motion cannot be steered");
  }
  return session;
}

Session::Session(std::string id, SessionConfig config,
                 std::shared_ptr<Outbox> outbox, uint64_t frame_limit,
                 absl::Time now, absl::Time first_due, int lookahead_frames,
                 FramePacer* pacer)
    : id_(std::move(id)),
      config_(std::move(config)),
      outbox_(std::move(outbox)),
      frame_limit_(frame_limit),
      started_(now),
      period_(absl::Seconds(1.0 / config_.model->fps)),
      lookahead_(config_.pacing == Pacing::kRealTime
                     ? lookahead_frames * period_
                     : absl::ZeroDuration()),
      pacer_(pacer),
      anchor_(first_due) {}

void Session::SendStarted() {
  v1::SessionResponse response;
  FillStarted(id_, config_, frame_limit_, config_.generator.rng_seed,
              response.mutable_started());
  response.mutable_started()->set_character_id(config_.character_id);
  outbox_->PushEvent(std::move(response));
  if (config_.goal.has_value()) {
    Notify(SessionNotice::Kind::kGoalAccepted,
           absl::StrCat(DescribeGoal(*config_.goal), " from frame 0"), 0);
  }
}

absl::Time Session::DueTime() const {
  return anchor_ + periods_since_anchor_ * period_;
}

absl::Time Session::NextDue(absl::Time now) const {
  if (state_ != State::kGenerating) return absl::InfiniteFuture();
  if (config_.pacing != Pacing::kRealTime) return now;
  const absl::Time generate_at = DueTime() - lookahead_;
  // Generated ahead as far as the outbox allows: wait for the due time (to
  // hold back then if the client still has not read).
  if (generate_at <= now && lookahead_ > absl::ZeroDuration() &&
      outbox_->FrameRoom() == 0) {
    return DueTime();
  }
  return generate_at;
}

void Session::HoldBack(absl::Time now) {
  while (DueTime() <= now) {
    ++periods_since_anchor_;
    ++frames_held_back_;
  }
  backpressure_pending_ = true;
}

bool Session::ReadyToStep(absl::Time now) {
  if (state_ != State::kGenerating) return false;
  bool ready = false;
  if (config_.pacing == Pacing::kAsFastAsRead) {
    ready = outbox_->ReserveFrame();
  } else if (DueTime() - lookahead_ <= now) {
    ready = outbox_->ReserveFrame();  // FrameStepped's push fills it
    if (!ready && DueTime() <= now) HoldBack(now);
  }
  if (ready && !timed_styles_.empty()) ApplyTimedStyles();
  if (ready && !timed_goals_.empty()) ApplyTimedGoals();
  return ready;
}

void Session::FrameStepped() {
  if (backpressure_pending_) {
    backpressure_pending_ =
        !Notify(SessionNotice::Kind::kBackpressure,
                absl::StrCat(
                    "the client read too slowly; generation was held back for ",
                    frames_held_back_,
                    " frame periods so far (frames are never dropped)"));
  }
  const uint64_t index = static_cast<uint64_t>(frame_.index);
  if (frame_.arrived) {
    Notify(SessionNotice::Kind::kGoalArrived,
           absl::StrCat("arrived at frame ", index,
                        frame_.stopped ? "; standing" : "; walking on"),
           index);
  }
  if (frame_.stopped) {
    Notify(SessionNotice::Kind::kStopped,
           absl::StrCat("standing from frame ", index), index);
  }
  if (frame_.started) {
    Notify(SessionNotice::Kind::kStarted,
           absl::StrCat("walking at its pace from frame ", index), index);
  }
  scratch_.Clear();
  FillFrame(model(), frame_, config_.frame, scratch_.mutable_frame());
  scratch_.mutable_frame()->set_character_id(config_.character_id);
  std::optional<absl::Time> due;
  if (config_.pacing == Pacing::kRealTime) due = DueTime();
  const bool hold = lookahead_ > absl::ZeroDuration();
  outbox_->PushFrame(std::move(scratch_), due, hold, style_received_);
  style_received_.reset();
  if (hold) pacer_->At(*due, outbox_);
  ++frames_sent_;
  ++periods_since_anchor_;
  if (frames_sent_ >= frame_limit_) state_ = State::kDone;
}

void Session::AnnounceDrain(absl::Duration left) {
  Notify(SessionNotice::Kind::kDraining,
         absl::StrCat("server draining (SIGTERM): this session ends with "
                      "UNAVAILABLE within ",
                      absl::FormatDuration(left),
                      "; open it on another server seeded with the frames "
                      "received (Seed.continue_frames)"));
}

bool Session::Notify(SessionNotice::Kind kind, std::string message,
                     std::optional<uint64_t> frame_index) {
  SessionNotice notice;
  notice.kind = kind;
  notice.message = std::move(message);
  notice.frame_index = frame_index.value_or(
      static_cast<uint64_t>(generator_->frames_generated()));
  notice.frames_held_back = frames_held_back_;
  v1::SessionResponse response;
  FillEvent(notice, response.mutable_event());
  response.mutable_event()->set_character_id(config_.character_id);
  return outbox_->PushEvent(std::move(response));
}

absl::Status Session::ApplyStyle(const StyleChange& change) {
  if (state_ == State::kDone) return absl::OkStatus();
  const uint64_t next_frame =
      static_cast<uint64_t>(generator_->frames_generated());
  if (change.at_frame <= next_frame) {
    // Waiting changes for this frame were sent earlier: they go first, so
    // this one wins.
    ApplyTimedStyles();
    SetGeneratorStyle(change, /*notify=*/true);
    return absl::OkStatus();
  }
  if (absl::Status s = CheckTimed("style", change.at_frame, frame_limit_,
                                  timed_styles_.size(), kMaxTimedStyleUpdates);
      !s.ok()) {
    return s;
  }
  InsertTimed(change, &timed_styles_);
  Notify(SessionNotice::Kind::kStyleUpdated,
         absl::StrFormat("style %s over %.3g s from frame %d (timed)",
                         FormatStyleVector(model(), change.target.weights()),
                         change.target.transition_seconds(), change.at_frame),
         change.at_frame);
  return absl::OkStatus();
}

void Session::SetGeneratorStyle(const StyleChange& change, bool notify) {
  generator_->SetStyle(change.target);
  // Timed changes (notify = false) were acknowledged when they arrived, and
  // their delay would measure the wait the client asked for; a paused
  // session's, the pause.
  if (!notify) return;
  if (state_ == State::kGenerating) style_received_ = change.received;
  Notify(SessionNotice::Kind::kStyleUpdated,
         absl::StrFormat("style %s over %.3g s from frame %d",
                         FormatStyleVector(model(), change.target.weights()),
                         change.target.transition_seconds(),
                         generator_->frames_generated()));
}

void Session::ApplyTimedStyles() {
  const uint64_t next_frame =
      static_cast<uint64_t>(generator_->frames_generated());
  size_t applied = 0;
  while (applied < timed_styles_.size() &&
         timed_styles_[applied].at_frame <= next_frame) {
    SetGeneratorStyle(timed_styles_[applied], /*notify=*/false);
    ++applied;
  }
  timed_styles_.erase(timed_styles_.begin(), timed_styles_.begin() + applied);
}

absl::Status Session::ApplyGoal(const GoalChange& change) {
  if (state_ == State::kDone) return absl::OkStatus();
  const uint64_t next_frame =
      static_cast<uint64_t>(generator_->frames_generated());
  if (change.at_frame <= next_frame) {
    ApplyTimedGoals();
    SetGeneratorGoal(change, /*notify=*/true);
    return absl::OkStatus();
  }
  if (absl::Status s = CheckTimed("goal", change.at_frame, frame_limit_,
                                  timed_goals_.size(), kMaxTimedGoals);
      !s.ok()) {
    return s;
  }
  InsertTimed(change, &timed_goals_);
  Notify(SessionNotice::Kind::kGoalAccepted,
         absl::StrCat(DescribeGoal(change.goal), " from frame ",
                      change.at_frame, " (timed)"),
         change.at_frame);
  return absl::OkStatus();
}

void Session::RejectGoal(const absl::Status& why) {
  if (state_ == State::kDone) return;
  Notify(
      SessionNotice::Kind::kGoalRejected,
      absl::StrCat(absl::StatusCodeToString(why.code()), ": ", why.message()));
}

void Session::SetGeneratorGoal(const GoalChange& change, bool notify) {
  // The boundary (requests.h) admits goals only for steerable sessions.
  if (!generator_->SetGoal(change.goal).ok()) return;
  if (!notify) return;
  Notify(SessionNotice::Kind::kGoalAccepted,
         absl::StrCat(DescribeGoal(change.goal), " from frame ",
                      generator_->frames_generated()));
}

void Session::ApplyTimedGoals() {
  const uint64_t next_frame =
      static_cast<uint64_t>(generator_->frames_generated());
  size_t applied = 0;
  while (applied < timed_goals_.size() &&
         timed_goals_[applied].at_frame <= next_frame) {
    SetGeneratorGoal(timed_goals_[applied], /*notify=*/false);
    ++applied;
  }
  timed_goals_.erase(timed_goals_.begin(), timed_goals_.begin() + applied);
}

void Session::Pause() {
  if (state_ != State::kGenerating) return;
  state_ = State::kPaused;
  style_received_.reset();
  Notify(SessionNotice::Kind::kPaused,
         "paused; send ACTION_RESUME to continue");
}

void Session::Resume(absl::Time first_due) {
  if (state_ != State::kPaused) return;
  state_ = State::kGenerating;
  // Frames generated ahead before the pause may still be queued: the next
  // frame is due no earlier than one period after the last of them (the old
  // schedule's next due time), or it would wait behind them and leave late.
  anchor_ = std::max(first_due, DueTime());
  periods_since_anchor_ = 0;
  Notify(SessionNotice::Kind::kResumed, "resumed");
}

void Session::Close() { state_ = State::kDone; }

std::string Session::Summary(absl::Time now) const {
  return absl::StrFormat(
      "model=%s mode=%s pacing=%s frames=%d duration=%.2fs held_back=%d "
      "events_dropped=%d half_closed=%s",
      config_.model_id, InterpolationModeToString(config_.generator.mode),
      PacingToString(config_.pacing), frames_sent_,
      absl::ToDoubleSeconds(now - started_), frames_held_back_,
      outbox_->events_dropped(), half_closed_ ? "yes" : "no");
}

}  // namespace stylemotion::server
