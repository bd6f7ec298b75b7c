// A thin logging header: abseil 20220623 has no absl/log. Lines go to stderr
// with a UTC timestamp and a severity letter, one fprintf per line so threads
// do not interleave.
#ifndef STYLEMOTION_COMMON_LOG_H_
#define STYLEMOTION_COMMON_LOG_H_

#include <cstdio>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace stylemotion {

inline void LogLine(char severity, const std::string& message) {
  const std::string stamp = absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ",
                                             absl::Now(), absl::UTCTimeZone());
  std::fprintf(stderr, "%c %s %s\n", severity, stamp.c_str(), message.c_str());
}

template <typename... Args>
void LogInfo(const Args&... args) {
  LogLine('I', absl::StrCat(args...));
}
template <typename... Args>
void LogWarning(const Args&... args) {
  LogLine('W', absl::StrCat(args...));
}
template <typename... Args>
void LogError(const Args&... args) {
  LogLine('E', absl::StrCat(args...));
}

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_LOG_H_
