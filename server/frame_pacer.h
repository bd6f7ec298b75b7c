// Releases frames that were generated ahead of time when they fall due.
//
// With lookahead (scheduler.h) a session's frame is generated up to K frame
// periods before it is due and queued in its Outbox held until then. The pacer
// is the one thread that wakes at due times and lets each outbox send what has
// come due, so sends never wait behind a tick's batch step: a step that takes
// longer than one period delays generation, not the frames already queued.
//
// Thread-safe: shard threads call At() as they queue frames.
#ifndef STYLEMOTION_SERVER_FRAME_PACER_H_
#define STYLEMOTION_SERVER_FRAME_PACER_H_

#include <memory>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "server/monotonic_clock.h"
#include "server/outbox.h"

namespace stylemotion::server {

class FramePacer {
 public:
  FramePacer() = default;
  ~FramePacer();  // Stop()

  FramePacer(const FramePacer&) = delete;
  FramePacer& operator=(const FramePacer&) = delete;

  void Start() ABSL_LOCKS_EXCLUDED(mu_);
  // Makes the releases still pending (at most the lookahead ahead), then joins
  // the thread. Idempotent.
  void Stop() ABSL_LOCKS_EXCLUDED(mu_);

  // Calls outbox->SendDue() at `when` (a MonotonicNow() time; at once if it
  // has passed). Keeps the outbox alive until then.
  void At(absl::Time when, std::shared_ptr<Outbox> outbox)
      ABSL_LOCKS_EXCLUDED(mu_);

  // Releases scheduled and not yet made (for tests and stats).
  int pending() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  struct Release {
    absl::Time when;
    std::shared_ptr<Outbox> outbox;
  };
  // Min-heap order on `when`.
  static bool Later(const Release& a, const Release& b) {
    return a.when > b.when;
  }
  bool Wakeable() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void Loop();

  mutable absl::Mutex mu_;
  MonotonicCondVar wake_;  // At() of an earlier release, Stop()
  std::vector<Release> heap_ ABSL_GUARDED_BY(mu_);
  // When the loop will next wake; At() of an earlier time wakes it sooner.
  absl::Time sleeping_until_ ABSL_GUARDED_BY(mu_) = absl::InfiniteFuture();
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
  std::vector<std::shared_ptr<Outbox>> due_;  // loop thread only
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_FRAME_PACER_H_
