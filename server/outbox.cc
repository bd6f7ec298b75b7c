#include "server/outbox.h"

#include <algorithm>
#include <iterator>
#include <string>
#include <utility>

#include "server/monotonic_clock.h"

namespace stylemotion::server {

Outbox::Outbox(const Options& options, absl::Time now)
    : options_(options),
      frame_capacity_(options.frame_capacity),
      started_(now),
      last_activity_(now) {}

void Outbox::Attach(StreamWriter* writer) {
  {
    absl::MutexLock lock(&mu_);
    writer_ = writer;
  }
  Pump();
}

void Outbox::Detach() {
  absl::MutexLock lock(&mu_);
  writer_ = nullptr;
  queue_.clear();
  frames_queued_ = events_queued_ = 0;
}

int Outbox::FrameRoom() const {
  absl::MutexLock lock(&mu_);
  if (finish_status_.has_value()) return 0;
  return std::max(0, frame_capacity_ - frames_queued_ - frames_reserved_);
}

bool Outbox::ReserveFrame() {
  absl::MutexLock lock(&mu_);
  if (finish_status_.has_value() ||
      frames_queued_ + frames_reserved_ >= frame_capacity_) {
    return false;
  }
  ++frames_reserved_;
  return true;
}

void Outbox::GrowFrameCapacity() {
  absl::MutexLock lock(&mu_);
  frame_capacity_ += options_.frame_capacity;
}

void Outbox::ShrinkFrameCapacity() {
  absl::MutexLock lock(&mu_);
  frame_capacity_ = std::max(options_.frame_capacity,
                             frame_capacity_ - options_.frame_capacity);
}

namespace {

// The crowd character a message is of ("": the stream's own session).
const std::string& CharacterOf(const v1::SessionResponse& message) {
  if (message.has_frame()) return message.frame().character_id();
  if (message.has_event()) return message.event().character_id();
  if (message.has_started()) return message.started().character_id();
  static const std::string* const kOwn = new std::string();
  return *kOwn;
}

}  // namespace

std::deque<Outbox::Entry>::iterator Outbox::InsertionPoint(const Entry& entry) {
  const std::string& character = CharacterOf(entry.message);
  auto at = queue_.end();
  while (at != queue_.begin()) {
    const Entry& before = *std::prev(at);
    const bool passable = before.hold &&
                          CharacterOf(before.message) != character &&
                          (!entry.due.has_value() || *entry.due < *before.due);
    if (!passable) break;
    --at;
  }
  return at;
}

void Outbox::NoteDepth() {
  high_water_ = std::max(high_water_, static_cast<int>(queue_.size()) +
                                          (write_in_flight_ ? 1 : 0));
}

bool Outbox::PushFrame(v1::SessionResponse message,
                       std::optional<absl::Time> due, bool hold,
                       std::optional<absl::Time> style_received) {
  {
    absl::MutexLock lock(&mu_);
    if (frames_reserved_ > 0) {
      --frames_reserved_;  // the slot ReserveFrame took
    } else if (frames_queued_ >= frame_capacity_) {
      return false;
    }
    if (finish_status_.has_value()) return false;
    Entry entry{std::move(message), due, hold && due.has_value(),
                style_received};
    queue_.insert(InsertionPoint(entry), std::move(entry));
    ++frames_queued_;
    NoteDepth();
  }
  Pump();
  return true;
}

bool Outbox::PushEvent(v1::SessionResponse message) {
  {
    absl::MutexLock lock(&mu_);
    if (finish_status_.has_value()) return false;
    if (events_queued_ >= options_.event_capacity) {
      ++events_dropped_;
      return false;
    }
    Entry entry{std::move(message), std::nullopt, false, std::nullopt};
    queue_.insert(InsertionPoint(entry), std::move(entry));
    ++events_queued_;
    NoteDepth();
  }
  Pump();
  return true;
}

void Outbox::RequestFinish(const absl::Status& status, bool drain) {
  {
    absl::MutexLock lock(&mu_);
    if (finished_) return;
    if (!finish_status_.has_value()) {
      finish_status_ = status;
      drain_ = drain;
    } else if (!drain && drain_) {
      // E.g. a cancel or an error while draining: stop writing at once. The
      // queued frames are dropped, so a draining OK no longer tells the truth.
      drain_ = false;
      if (!status.ok()) finish_status_ = status;
    }
    if (!drain_) {
      queue_.clear();
      frames_queued_ = events_queued_ = 0;
    }
  }
  Pump();
}

bool Outbox::finish_requested() const {
  absl::MutexLock lock(&mu_);
  return finish_status_.has_value();
}

void Outbox::OnWriteDone(bool ok) {
  std::function<void()> on_room;
  {
    absl::MutexLock lock(&mu_);
    write_in_flight_ = false;
    // Free the written message (a frame's sub-messages are ~2 KB): an idle
    // session should hold no copy of its last frame (docs/PERFORMANCE.md).
    // Frames are built afresh each time, so this allocates nothing more.
    current_ = v1::SessionResponse();
    if (ok) {
      last_activity_ = MonotonicNow();
      on_room = on_room_;
    } else if (!finish_status_.has_value() || drain_) {
      // The stream is broken (cancelled or disconnected): nothing more can be
      // written.
      if (!finish_status_.has_value()) {
        finish_status_ =
            absl::CancelledError("write failed: the client went away");
      }
      drain_ = false;
      queue_.clear();
      frames_queued_ = events_queued_ = 0;
    }
  }
  Pump();
  if (on_room) on_room();
}

void Outbox::NoteClientMessage(absl::Time now) {
  absl::MutexLock lock(&mu_);
  last_activity_ = std::max(last_activity_, now);
}

void Outbox::SetOnRoom(std::function<void()> on_room) {
  absl::MutexLock lock(&mu_);
  on_room_ = std::move(on_room);
}

absl::Time Outbox::last_activity() const {
  absl::MutexLock lock(&mu_);
  return last_activity_;
}

int Outbox::high_water() const {
  absl::MutexLock lock(&mu_);
  return high_water_;
}

int64_t Outbox::events_dropped() const {
  absl::MutexLock lock(&mu_);
  return events_dropped_;
}

void Outbox::CountFrameWrite(const Entry& frame, absl::Time now) {
  const bool first = !frame_written_;
  frame_written_ = true;
  StreamLatencies* latencies = options_.latencies.get();
  if (latencies == nullptr) return;
  if (frame.due.has_value())
    latencies->frame_lateness.Observe(now - *frame.due);
  if (first) latencies->time_to_first_frame.Observe(now - started_);
  if (frame.style_received.has_value()) {
    latencies->style_update_delay.Observe(now - *frame.style_received);
  }
}

void Outbox::Pump() {
  StreamWriter* writer = nullptr;
  const v1::SessionResponse* to_write = nullptr;
  std::optional<absl::Status> to_finish;
  {
    absl::MutexLock lock(&mu_);
    if (finished_ || writer_ == nullptr || write_in_flight_) return;
    if (!queue_.empty()) {
      Entry& front = queue_.front();
      const absl::Time now = MonotonicNow();
      if (front.hold && *front.due > now) return;  // SendDue() at its time
      current_ = std::move(front.message);
      if (current_.has_frame()) {
        if (front.due.has_value()) {
          v1::Frame* frame = current_.mutable_frame();
          frame->set_lateness_seconds(
              std::max(0.0, absl::ToDoubleSeconds(now - *front.due)));
          frame->set_due_unix_micros(
              absl::ToUnixMicros(ToWallTime(*front.due)));
        }
        CountFrameWrite(front, now);
        --frames_queued_;
      } else {
        --events_queued_;
      }
      queue_.pop_front();
      write_in_flight_ = true;
      writer = writer_;
      to_write = &current_;
    } else if (finish_status_.has_value()) {
      finished_ = true;
      writer = writer_;
      to_finish = *finish_status_;
    } else {
      return;
    }
  }
  if (to_write != nullptr) {
    writer->StartWriteMessage(to_write);
  } else {
    writer->FinishStream(*to_finish);
  }
}

}  // namespace stylemotion::server
