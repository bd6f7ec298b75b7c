// A bound on how many log lines a kind of event may write a second, so a
// flood of bad clients cannot fill the disk or slow the server with its own
// log. Lines over the bound are counted, and the next line allowed says how
// many were left out.
//
//   static LogRateLimit rejected("rejected requests", 20);
//   if (rejected.Allow(&note)) LogWarning("...", note);
#ifndef STYLEMOTION_COMMON_LOG_RATE_LIMIT_H_
#define STYLEMOTION_COMMON_LOG_RATE_LIMIT_H_

#include <cstdint>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace stylemotion {

class LogRateLimit {
 public:
  LogRateLimit(const char* what, int lines_per_second)
      : what_(what), lines_per_second_(lines_per_second) {}

  // Whether a line may be written now. When lines were left out since the
  // last one written, *note (if given) becomes " (N more <what> not logged)";
  // else it is cleared.
  bool Allow(std::string* note = nullptr) ABSL_LOCKS_EXCLUDED(mu_) {
    const absl::Time now = absl::Now();
    absl::MutexLock lock(&mu_);
    if (now - window_start_ >= absl::Seconds(1)) {
      window_start_ = now;
      written_in_window_ = 0;
    }
    if (written_in_window_ >= lines_per_second_) {
      ++suppressed_;
      return false;
    }
    ++written_in_window_;
    if (note != nullptr) {
      *note = suppressed_ == 0 ? std::string()
                               : absl::StrCat(" (", suppressed_, " more ",
                                              what_, " not logged)");
    }
    suppressed_ = 0;
    return true;
  }

  // Lines left out since the last one written.
  int64_t suppressed() const ABSL_LOCKS_EXCLUDED(mu_) {
    absl::MutexLock lock(&mu_);
    return suppressed_;
  }

 private:
  const char* const what_;
  const int lines_per_second_;
  mutable absl::Mutex mu_;
  absl::Time window_start_ ABSL_GUARDED_BY(mu_) = absl::InfinitePast();
  int written_in_window_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t suppressed_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_LOG_RATE_LIMIT_H_
