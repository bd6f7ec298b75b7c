// Sends a style schedule (style_schedule.h) to a live session as its frames
// arrive, each key timed to its frame so the server applies it exactly where
// a bake of the same schedule would. The CLI's `stream` uses it; so can any
// program that drives a session from a timeline.
//
// Per frame received: keys whose time is within `lead` of the frame's are
// sent with at_frame = the first frame at or after the key; at most
// `max_in_flight` keys wait on the server at once (it refuses more than 16);
// a key on or after the session's last frame is not sent (the server would
// refuse it) and is reported as such, as a bake ignores it.
#ifndef STYLEMOTION_CLIENT_STYLE_SENDER_H_
#define STYLEMOTION_CLIENT_STYLE_SENDER_H_

#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "client/style_schedule.h"

namespace stylemotion::client {

// The frame a key at `at` applies from: the first frame at or after it, as the
// server maps bake keys (server/requests.cc), clamped so that a key far beyond
// any clip does not overflow.
uint64_t FrameOfKey(absl::Duration at, double fps);

class ScheduledStyleSender {
 public:
  struct Options {
    absl::Duration lead = absl::Seconds(1);
    size_t max_in_flight = 8;
  };
  // What the sender did with one key.
  struct Sent {
    const StyleKeyframe* key = nullptr;
    uint64_t at_frame = 0;
    absl::Status status;  // the send's, or why it was not sent
  };
  // Sends one update (LiveSession::SetStyle's arguments).
  using SendFn =
      std::function<absl::Status(const StyleWeights& weights,
                                 absl::Duration transition, uint64_t at_frame)>;

  // Key 0 is the session's opening style and is not sent. `frame_limit` is
  // the session's (0: no limit). `schedule` must outlive the sender.
  ScheduledStyleSender(const StyleSchedule& schedule, double fps,
                       uint64_t frame_limit, Options options);
  ScheduledStyleSender(const StyleSchedule& schedule, double fps,
                       uint64_t frame_limit)
      : ScheduledStyleSender(schedule, fps, frame_limit, Options()) {}

  // Called with each frame received (its index and time); sends what is due
  // through `send` and returns what it did, for the caller to log.
  std::vector<Sent> OnFrame(uint64_t frame_index, double frame_seconds,
                            const SendFn& send);

  // Whether every key has been sent or skipped.
  bool done() const { return next_key_ >= schedule_.size(); }

 private:
  const StyleSchedule& schedule_;
  double fps_;
  uint64_t frame_limit_;
  Options options_;
  size_t next_key_ = 1;
  std::deque<uint64_t> in_flight_;  // at_frame of keys sent, ascending
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_STYLE_SENDER_H_
