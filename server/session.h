// One live session's state machine, owned by the scheduler thread (scheduler.h)
// and touched by no other thread, so it needs no lock. What it shares with its
// reactor is the Outbox.
//
//   GENERATING --pause--> PAUSED --resume--> GENERATING
//   GENERATING/PAUSED --close | frame limit--> DONE (the scheduler then drains
//   the outbox with OK and releases the slot)
//
// Pacing. Real time: frame i is due at anchor + (i - anchor_index + held) /
// fps. The anchor is the session start (snapped by the scheduler to its tick
// grid, so sessions of one model fall due in the same tick) and moves to "now"
// on resume. A due frame that finds the outbox full is held back: generation
// skips that frame period (the schedule shifts, nothing is dropped) and
// frames_held_back counts it; once the client reads again a KIND_BACKPRESSURE
// event precedes the next frame. Fast: a frame whenever the outbox has room.
//
// Generating ahead (lookahead_frames K > 0, real time only). A frame may be
// generated up to K frame periods before it is due. It is converted and queued
// at once, held in the Outbox until its due time, when the FramePacer releases
// it (frame_pacer.h): its send time then includes neither the batch's step
// time nor a step that overran a period, as long as generation stays less than
// K periods behind. A style update, pause or close takes effect K frames later
// than without lookahead (frames already queued are still sent). Hold-back
// happens when a frame falls due and the outbox still has no room for it. At
// the frame limit the session is DONE (and its slot free) once its last frame
// is queued; the stream ends when the outbox has sent it.
#ifndef STYLEMOTION_SERVER_SESSION_H_
#define STYLEMOTION_SERVER_SESSION_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "models/generate/generator.h"
#include "server/frame_pacer.h"
#include "server/outbox.h"
#include "server/types.h"

namespace stylemotion::server {

class Session {
 public:
  enum class State { kGenerating, kPaused, kDone };

  // `frame_limit` is the effective limit (> 0); `first_due` when frame 0 is due
  // in real time; `lookahead_frames` how many frame periods early a real-time
  // frame may be generated (0: when due), with `pacer` releasing them (needed
  // when lookahead_frames > 0). Errors come from the generator (e.g. a bad
  // seed).
  static absl::StatusOr<std::unique_ptr<Session>> Create(
      std::string id, SessionConfig config, std::shared_ptr<Outbox> outbox,
      uint64_t frame_limit, absl::Time now, absl::Time first_due,
      int lookahead_frames = 0, FramePacer* pacer = nullptr);

  const std::string& id() const { return id_; }
  const SessionConfig& config() const { return config_; }
  const StyleModel& model() const { return *config_.model; }
  Pacing pacing() const { return config_.pacing; }
  State state() const { return state_; }
  Outbox& outbox() { return *outbox_; }
  uint64_t frame_limit() const { return frame_limit_; }
  uint64_t frames_sent() const { return frames_sent_; }
  uint64_t frames_held_back() const { return frames_held_back_; }
  // Its tenant's and model's counters in the scheduler's stats (set at
  // admission; written under the scheduler's stats lock).
  TenantModelCounts* counts = nullptr;

  // Pushes SessionStarted.
  void SendStarted();

  // Real time: when the scheduler must next look at the session: when its next
  // frame may be generated (its due time less the lookahead), or, if that has
  // passed and the outbox is full, its due time (InfiniteFuture when not
  // generating). Fast: `now` while generating.
  absl::Time NextDue(absl::Time now) const;
  // Whether to step this session in the tick at `now`. Holds a due real-time
  // frame back when the outbox is full.
  bool ReadyToStep(absl::Time now);

  // The batch step writes the next frame here, then calls FrameStepped.
  Generator& generator() { return *generator_; }
  GeneratedFrame* frame_buffer() { return &frame_; }
  // After the batch step: converts the frame and queues it (held until due
  // with lookahead). Runs on a generation thread while the scheduler thread
  // waits for the tick's shards (scheduler.h).
  void FrameStepped();

  // Commands from the client.
  //
  // A style change applies from the next frame generated, or, timed
  // (change.at_frame later than that), waits until its frame is next. Errors
  // end the session (the scheduler releases it): RESOURCE_EXHAUSTED when
  // kMaxTimedStyleUpdates already wait, OUT_OF_RANGE for a frame at or past
  // the frame limit.
  absl::Status ApplyStyle(const StyleChange& change);
  static constexpr int kMaxTimedStyleUpdates = 16;
  // A locomotion goal, applied or timed as a style change is
  // (KIND_GOAL_ACCEPTED); the same errors, for kMaxTimedGoals, which the
  // caller reports with RejectGoal: a bad goal does not end the session.
  absl::Status ApplyGoal(const GoalChange& change);
  void RejectGoal(const absl::Status& why);
  static constexpr int kMaxTimedGoals = 16;
  void Pause();
  // Real-time frames continue from `first_due`, or from after the frames
  // still queued from before the pause (lookahead) if that is later.
  void Resume(absl::Time first_due);
  void Close();
  void NoteHalfClose() { half_closed_ = true; }
  // The server is draining: a KIND_DRAINING event saying the session ends
  // within `left`.
  void AnnounceDrain(absl::Duration left);

  // "model=default_hfcrbm mode=multipath pacing=real_time frames=90
  // duration=3.0s ..."
  std::string Summary(absl::Time now) const;

 private:
  Session(std::string id, SessionConfig config, std::shared_ptr<Outbox> outbox,
          uint64_t frame_limit, absl::Time now, absl::Time first_due,
          int lookahead_frames, FramePacer* pacer);
  // False when the outbox had no room for the event. `frame_index`: the
  // frame it names (default: the next frame generated).
  bool Notify(SessionNotice::Kind kind, std::string message,
              std::optional<uint64_t> frame_index = std::nullopt);
  absl::Time DueTime() const;
  // Skips every frame period that has come due by `now` (no outbox room).
  void HoldBack(absl::Time now);
  // Hands `change` to the generator (KIND_STYLE_UPDATED when `notify`).
  void SetGeneratorStyle(const StyleChange& change, bool notify);
  // Applies the timed changes whose frame is the next one generated.
  void ApplyTimedStyles();
  void SetGeneratorGoal(const GoalChange& change, bool notify);
  void ApplyTimedGoals();

  const std::string id_;
  const SessionConfig config_;
  const std::shared_ptr<Outbox> outbox_;
  const uint64_t frame_limit_;
  const absl::Time started_;
  const absl::Duration period_;
  const absl::Duration lookahead_;  // zero unless real time with lookahead
  FramePacer* const pacer_;         // releases held frames (lookahead only)
  std::unique_ptr<Generator> generator_;
  GeneratedFrame frame_;
  v1::SessionResponse scratch_;

  State state_ = State::kGenerating;
  absl::Time anchor_;
  int64_t periods_since_anchor_ = 0;  // frames sent plus periods held back
  uint64_t frames_sent_ = 0;
  uint64_t frames_held_back_ = 0;
  bool backpressure_pending_ = false;
  bool half_closed_ = false;
  // When the latest style update not yet in a frame was read.
  std::optional<absl::Time> style_received_;
  // Timed changes waiting for their frame, by at_frame, in the order sent
  // within a frame.
  std::vector<StyleChange> timed_styles_;
  std::vector<GoalChange> timed_goals_;  // the same, for goals
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_SESSION_H_
