// The server's clock for pacing, timeouts and latencies.
//
// absl::Now() follows the wall clock, which NTP, a VM resume or an operator
// can step: stepped back 10 s, every real-time stream froze for 10 s; stepped
// forward, every frame came out "late" at once. MonotonicNow() advances with
// CLOCK_MONOTONIC (std::chrono::steady_clock) instead. Its values are
// absl::Time, anchored to the wall clock once (at the first call), so they
// read as dates in logs and tests; ToWallTime() gives the wall-clock time of
// one for clients (Frame.due_unix_micros).
//
// Timed waits must not take these values as absl deadlines: abseil 20220623
// waits on CLOCK_REALTIME, so a wait in progress would stretch by a step.
// WaitUntil() waits on steady_clock.
#ifndef STYLEMOTION_SERVER_MONOTONIC_CLOCK_H_
#define STYLEMOTION_SERVER_MONOTONIC_CLOCK_H_

#include <condition_variable>
#include <functional>

#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace stylemotion::server {

absl::Time MonotonicNow();

// The wall-clock time that corresponds to `monotonic` (a MonotonicNow() value)
// on the wall clock as it reads now.
absl::Time ToWallTime(absl::Time monotonic);

// A condition variable for state guarded by an absl::Mutex, whose timed waits
// run on steady_clock. Whoever changes what `ready` reads must call Notify()
// (absl's own Await re-checks conditions on every unlock; this does not).
class MonotonicCondVar {
 public:
  // With `mu` held: waits until ready() or MonotonicNow() >= deadline
  // (absl::InfiniteFuture(): no deadline). Returns ready().
  bool WaitUntil(absl::Mutex& mu, absl::Time deadline,
                 const std::function<bool()>& ready);
  void Notify() { cv_.notify_all(); }

 private:
  std::condition_variable_any cv_;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_MONOTONIC_CLOCK_H_
