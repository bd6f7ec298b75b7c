#include "server/session.h"

#include <algorithm>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "models/model/style_spec.h"
#include "server/conversions.h"

namespace stylemotion::server {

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
  outbox_->PushEvent(std::move(response));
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
    ready = outbox_->FrameRoom() > 0;
  } else if (DueTime() - lookahead_ <= now) {
    ready = outbox_->FrameRoom() > 0;
    if (!ready && DueTime() <= now) HoldBack(now);
  }
  if (ready && !timed_styles_.empty()) ApplyTimedStyles();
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
  scratch_.Clear();
  FillFrame(model(), frame_, config_.frame, scratch_.mutable_frame());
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
  if (change.at_frame >= frame_limit_) {
    return absl::OutOfRangeError(absl::StrCat(
        "style.at_frame: frame ", change.at_frame,
        " is at or past the session's frame limit of ", frame_limit_,
        " frames (open.frame_limit, capped by --max_frames_per_session)"));
  }
  if (static_cast<int>(timed_styles_.size()) >= kMaxTimedStyleUpdates) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "style.at_frame: ", kMaxTimedStyleUpdates,
        " timed style updates are already waiting (the most a session may "
        "have); send the next once one has applied"));
  }
  // After every waiting change for the same frame or an earlier one: those
  // for one frame apply in the order sent.
  const auto position = std::upper_bound(
      timed_styles_.begin(), timed_styles_.end(), change.at_frame,
      [](uint64_t frame, const StyleChange& waiting) {
        return frame < waiting.at_frame;
      });
  timed_styles_.insert(position, change);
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
