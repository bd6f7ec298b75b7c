// The rate limit on per-session log lines: at most its bound a second, and
// the next line written says how many were left out.
#include <string>

#include "absl/time/clock.h"
#include "common/log_rate_limit.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace stylemotion {
namespace {

using ::testing::HasSubstr;

TEST(LogRateLimit, AllowsItsBoundASecondAndCountsTheRest) {
  LogRateLimit limit("session lines", 3);
  std::string note = "unchanged";
  int allowed = 0;
  for (int i = 0; i < 10; ++i) allowed += limit.Allow(&note) ? 1 : 0;
  EXPECT_EQ(allowed, 3);
  EXPECT_EQ(note, "");  // nothing was left out before the third line
  EXPECT_EQ(limit.suppressed(), 7);
  absl::SleepFor(absl::Milliseconds(1100));  // the next second's window
  ASSERT_TRUE(limit.Allow(&note));
  EXPECT_THAT(note, HasSubstr("(7 more session lines not logged)"));
  EXPECT_EQ(limit.suppressed(), 0);
}

}  // namespace
}  // namespace stylemotion
