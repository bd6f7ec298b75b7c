// The per-session log lines (opened, ended, refused, a rejected request)
// share one bound, 50 lines a second: a flood of bad or short-lived streams
// writes a note of how many lines were left out instead of a line each.
#ifndef STYLEMOTION_SERVER_SESSION_LOG_H_
#define STYLEMOTION_SERVER_SESSION_LOG_H_

#include <string>

#include "common/log.h"
#include "common/log_rate_limit.h"

namespace stylemotion::server {

inline constexpr int kSessionLogLinesPerSecond = 50;

inline LogRateLimit& SessionLogLimit() {
  static LogRateLimit* const limit =
      new LogRateLimit("session lines", kSessionLogLinesPerSecond);
  return *limit;
}

template <typename... Args>
void LogSessionInfo(const Args&... args) {
  std::string note;
  if (SessionLogLimit().Allow(&note)) LogInfo(args..., note);
}

template <typename... Args>
void LogSessionWarning(const Args&... args) {
  std::string note;
  if (SessionLogLimit().Allow(&note)) LogWarning(args..., note);
}

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_SESSION_LOG_H_
