// A session's bounded queue of outgoing messages and the one-outstanding-write
// machinery of its stream (style guide section 6). Shared (shared_ptr) by the
// scheduler's threads, which push (the loop thread and the shard threads), the
// frame pacer, which releases held frames (frame_pacer.h), and the session's
// reactor, which reports write completions; it outlives whichever lets go
// last.
//
//  * Frames are pushed only while FrameRoom() > 0: the scheduler holds
//    generation back rather than dropping frames. Events (started, style
//    updated, ...) have a separate small budget; an event that finds it full
//    is dropped and counted (frames carry the weights in effect, so nothing is
//    lost that the frames do not also say).
//  * Messages go out in the order queued, except that a crowd character's
//    message may pass other characters' frames held for a later time
//    (InsertionPoint).
//  * At most one write is in flight. Decisions are made under the lock and
//    StartWrite / Finish are called after releasing it.
//  * Finish is called exactly once: after the queue drains (drain = true) or
//    at once (drain = false, the queue is discarded), and never while a write
//    is in flight.
#ifndef STYLEMOTION_SERVER_OUTBOX_H_
#define STYLEMOTION_SERVER_OUTBOX_H_

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "server/latency_histogram.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::server {

// What the outbox needs from a stream; the session reactor implements it. Calls
// come from any thread, never under the outbox lock.
class StreamWriter {
 public:
  virtual ~StreamWriter() = default;
  // The message stays alive and unchanged until Outbox::OnWriteDone.
  virtual void StartWriteMessage(const v1::SessionResponse* message) = 0;
  virtual void FinishStream(const absl::Status& status) = 0;
};

class Outbox {
 public:
  struct Options {
    int frame_capacity = 8;
    int event_capacity = 8;
    // Where the writes' latencies are counted (frame lateness, time to the
    // first frame, style update delay); none when null.
    std::shared_ptr<StreamLatencies> latencies;
  };
  // `now`: when the stream started (time to first frame counts from it).
  // Every time an Outbox takes is a MonotonicNow() time (monotonic_clock.h).
  Outbox(const Options& options, absl::Time now);

  Outbox(const Outbox&) = delete;
  Outbox& operator=(const Outbox&) = delete;

  // The stream to write to. Detach() (in the reactor's OnDone) forgets it.
  void Attach(StreamWriter* writer) ABSL_LOCKS_EXCLUDED(mu_);
  void Detach() ABSL_LOCKS_EXCLUDED(mu_);

  // Free frame slots (neither queued nor reserved); 0 once a finish was
  // requested.
  int FrameRoom() const ABSL_LOCKS_EXCLUDED(mu_);
  // Takes a slot for a frame about to be made, which its PushFrame then
  // fills; false without room. Several sessions (a crowd's characters) share
  // one outbox and are stepped together, so each must hold its slot from
  // the readiness check to the push, or some of their frames would find the
  // outbox full.
  bool ReserveFrame() ABSL_LOCKS_EXCLUDED(mu_);
  // Crowds: room for one more character's frames (another frame_capacity),
  // and back when it ends (never below frame_capacity).
  void GrowFrameCapacity() ABSL_LOCKS_EXCLUDED(mu_);
  void ShrinkFrameCapacity() ABSL_LOCKS_EXCLUDED(mu_);
  // Queues a frame. With `due` set, its lateness (send time - due) and due
  // time are filled in when its write starts. With `hold` too, it is not
  // written before `due`: whoever queued it early must call SendDue() then
  // (frame_pacer.h), and what is queued behind it waits with it.
  // `style_received`: when the server read the style update this frame is the
  // first to show (its write then counts in
  // StreamLatencies::style_update_delay). False (and nothing queued) without
  // room.
  bool PushFrame(v1::SessionResponse message, std::optional<absl::Time> due,
                 bool hold = false,
                 std::optional<absl::Time> style_received = std::nullopt)
      ABSL_LOCKS_EXCLUDED(mu_);
  // Queues a non-frame message. False when the event budget is full (counted).
  bool PushEvent(v1::SessionResponse message) ABSL_LOCKS_EXCLUDED(mu_);

  // Ends the stream with `status`. The first request wins, except that a later
  // immediate one turns a draining finish into an immediate one, and its status
  // replaces the draining one's when it is an error (queued frames are lost).
  void RequestFinish(const absl::Status& status, bool drain)
      ABSL_LOCKS_EXCLUDED(mu_);
  bool finish_requested() const ABSL_LOCKS_EXCLUDED(mu_);

  // Starts the next write if the front message may go now (a held frame
  // whose due time has come).
  void SendDue() ABSL_LOCKS_EXCLUDED(mu_) { Pump(); }

  // From the reactor.
  void OnWriteDone(bool ok) ABSL_LOCKS_EXCLUDED(mu_);
  void NoteClientMessage(absl::Time now) ABSL_LOCKS_EXCLUDED(mu_);

  // Called (outside the lock) after each completed write, e.g. to wake the
  // scheduler for a session paced by its reader. Set before the first push.
  void SetOnRoom(std::function<void()> on_room) ABSL_LOCKS_EXCLUDED(mu_);

  // The later of the last client message and the last completed write.
  absl::Time last_activity() const ABSL_LOCKS_EXCLUDED(mu_);
  // Most messages ever queued at once (a write in flight included).
  int high_water() const ABSL_LOCKS_EXCLUDED(mu_);
  int64_t events_dropped() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  struct Entry {
    v1::SessionResponse message;
    std::optional<absl::Time> due;
    bool hold = false;  // not before `due`
    std::optional<absl::Time> style_received;
  };
  // Where a new entry goes: at the end, or before the held frames at the
  // end that are of other crowd characters and due later than it (an event:
  // before any such frames). So a character that joins a stream whose other
  // characters have frames queued ahead is not held behind them; each
  // character's own messages keep their order.
  std::deque<Entry>::iterator InsertionPoint(const Entry& entry)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Starts the next write or the finish if one is due.
  void Pump() ABSL_LOCKS_EXCLUDED(mu_);
  void NoteDepth() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The latencies of a frame whose write starts at `now`.
  void CountFrameWrite(const Entry& frame, absl::Time now)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const Options options_;
  // Frame slots: options_.frame_capacity, once more per character the stream
  // carries (GrowFrameCapacity).
  int frame_capacity_ ABSL_GUARDED_BY(mu_);
  const absl::Time started_;
  mutable absl::Mutex mu_;
  StreamWriter* writer_ ABSL_GUARDED_BY(mu_) = nullptr;
  std::deque<Entry> queue_ ABSL_GUARDED_BY(mu_);
  int frames_queued_ ABSL_GUARDED_BY(mu_) = 0;
  int frames_reserved_ ABSL_GUARDED_BY(mu_) = 0;  // ReserveFrame, not pushed
  int events_queued_ ABSL_GUARDED_BY(mu_) = 0;
  v1::SessionResponse current_
      ABSL_GUARDED_BY(mu_);  // owned by gRPC while in flight
  bool write_in_flight_ ABSL_GUARDED_BY(mu_) = false;
  std::optional<absl::Status> finish_status_ ABSL_GUARDED_BY(mu_);
  bool drain_ ABSL_GUARDED_BY(mu_) = true;
  bool finished_ ABSL_GUARDED_BY(mu_) = false;  // Finish was called
  std::function<void()> on_room_ ABSL_GUARDED_BY(mu_);
  absl::Time last_activity_ ABSL_GUARDED_BY(mu_);
  int high_water_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t events_dropped_ ABSL_GUARDED_BY(mu_) = 0;
  bool frame_written_ ABSL_GUARDED_BY(mu_) = false;  // any frame so far
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_OUTBOX_H_
