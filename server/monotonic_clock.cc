#include "server/monotonic_clock.h"

#include <algorithm>
#include <chrono>

#include "absl/time/clock.h"

namespace stylemotion::server {
namespace {

struct Anchor {
  // The kernel's wall clock, as ToWallTime reads it.
  absl::Time wall = absl::FromChrono(std::chrono::system_clock::now());
  std::chrono::steady_clock::time_point steady =
      std::chrono::steady_clock::now();
};

const Anchor& TheAnchor() {
  static const Anchor anchor;
  return anchor;
}

// absl::Mutex has Lock()/Unlock(); condition_variable_any wants
// lock()/unlock().
class MutexAdapter {
 public:
  explicit MutexAdapter(absl::Mutex& mu) : mu_(mu) {}
  void lock() { mu_.Lock(); }
  void unlock() { mu_.Unlock(); }

 private:
  absl::Mutex& mu_;
};

}  // namespace

absl::Time MonotonicNow() {
  const Anchor& anchor = TheAnchor();
  return anchor.wall +
         absl::FromChrono(std::chrono::steady_clock::now() - anchor.steady);
}

absl::Time ToWallTime(absl::Time monotonic) {
  // The wall clock minus the monotonic one, from a wall-clock read bracketed
  // by two monotonic reads: a thread preempted between two reads would shift
  // the result by the preemption (up to a scheduler slice, milliseconds), so
  // the tightest of a few brackets counts. Both clocks are the kernel's
  // (absl::Now() interpolates on its own, a few microseconds apart).
  using std::chrono::steady_clock;
  using std::chrono::system_clock;
  constexpr auto kTightEnough = std::chrono::microseconds(1);
  steady_clock::duration best_gap = steady_clock::duration::max();
  absl::Duration offset;
  for (int attempt = 0; attempt < 4 && best_gap > kTightEnough; ++attempt) {
    const steady_clock::time_point before = steady_clock::now();
    const system_clock::time_point wall = system_clock::now();
    const steady_clock::time_point after = steady_clock::now();
    if (after - before >= best_gap) continue;
    best_gap = after - before;
    const absl::Time monotonic_mid =
        TheAnchor().wall +
        absl::FromChrono(before + (after - before) / 2 - TheAnchor().steady);
    offset = absl::FromChrono(wall) - monotonic_mid;
  }
  return monotonic + offset;
}

bool MonotonicCondVar::WaitUntil(absl::Mutex& mu, absl::Time deadline,
                                 const std::function<bool()>& ready) {
  MutexAdapter lock(mu);
  if (deadline == absl::InfiniteFuture()) {
    cv_.wait(lock, ready);
    return true;
  }
  // Far deadlines are capped (a day) so the steady_clock sum cannot overflow;
  // callers loop on their own deadline.
  const absl::Duration wait =
      std::min(deadline - MonotonicNow(), absl::Hours(24));
  const auto until =
      std::chrono::steady_clock::now() + absl::ToChronoNanoseconds(wait);
  return cv_.wait_until(lock, until, ready);
}

}  // namespace stylemotion::server
