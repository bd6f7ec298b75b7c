#include "server/monotonic_clock.h"

#include <algorithm>
#include <chrono>

#include "absl/time/clock.h"

namespace stylemotion::server {
namespace {

struct Anchor {
  absl::Time wall = absl::Now();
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
  return monotonic + (absl::Now() - MonotonicNow());
}

bool MonotonicCondVar::WaitUntil(absl::Mutex& mu,
                                 absl::Time deadline,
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
