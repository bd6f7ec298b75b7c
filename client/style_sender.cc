#include "client/style_sender.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace stylemotion::client {

uint64_t FrameOfKey(absl::Duration at, double fps) {
  return static_cast<uint64_t>(std::max(
      0.0, std::ceil(std::min(absl::ToDoubleSeconds(at) * fps, 1e15) - 1e-6)));
}

ScheduledStyleSender::ScheduledStyleSender(const StyleSchedule& schedule,
                                           double fps, uint64_t frame_limit,
                                           Options options)
    : schedule_(schedule),
      fps_(fps),
      frame_limit_(frame_limit),
      options_(options) {}

std::vector<ScheduledStyleSender::Sent> ScheduledStyleSender::OnFrame(
    uint64_t frame_index, double frame_seconds, const SendFn& send) {
  std::vector<Sent> sent;
  while (!in_flight_.empty() && in_flight_.front() <= frame_index)
    in_flight_.pop_front();
  const double lead = absl::ToDoubleSeconds(options_.lead);
  while (next_key_ < schedule_.size() &&
         in_flight_.size() < options_.max_in_flight &&
         frame_seconds + lead >=
             absl::ToDoubleSeconds(schedule_[next_key_].at) - 1e-9) {
    const StyleKeyframe& key = schedule_[next_key_++];
    Sent result;
    result.key = &key;
    result.at_frame = FrameOfKey(key.at, fps_);
    if (frame_limit_ > 0 && result.at_frame >= frame_limit_) {
      result.status = absl::OutOfRangeError(absl::StrCat(
          "frame ", result.at_frame, " is past the session's last frame (",
          frame_limit_ - 1, ")"));
    } else {
      result.status = send(key.weights, key.transition, result.at_frame);
    }
    if (result.status.ok()) in_flight_.push_back(result.at_frame);
    sent.push_back(std::move(result));
  }
  return sent;
}

}  // namespace stylemotion::client
