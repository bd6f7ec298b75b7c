// Admission by headroom: the seconds a unit of step cost takes are learnt
// from the passes, and a session is admitted only while the tick, with it,
// stays within the target.
#include "server/admission.h"

#include "gtest/gtest.h"

namespace stylemotion::server {
namespace {

// A bake takes a core: on 2 cores with no bake yet, the sessions' 40% of the
// tick becomes 80% of the one core left.
TEST(Admission, ABakeIsAdmittedWhileTheCoresLeftHoldTheSessions) {
  EXPECT_TRUE(AdmitsBake(0.4, 2, 2, 0, 0.8));
  EXPECT_FALSE(AdmitsBake(0.45, 2, 2, 0, 0.8));
  EXPECT_TRUE(AdmitsBake(0.2, 4, 4, 1, 0.8));   // 0.2 * 4 / 2 = 0.4
  EXPECT_FALSE(AdmitsBake(0.1, 2, 2, 1, 0.8));  // no core left
  EXPECT_TRUE(AdmitsBake(0.7, 1, 2, 0, 0.8));   // a spare core: no cost
  EXPECT_TRUE(AdmitsBake(0.0, 2, 2, 5, 0.8));   // no real-time session runs
  EXPECT_TRUE(AdmitsBake(0.99, 2, 2, 5, 0.0));  // off
}

TEST(Admission, AdmitsEverythingBeforeItHasMeasuredAndWhenOff) {
  Admission off(absl::Milliseconds(33), 0);
  off.ObserveStep(absl::Milliseconds(30), 1000);
  EXPECT_TRUE(off.Admits(1e9, 200));
  Admission fresh(absl::Milliseconds(33), 0.8);
  EXPECT_TRUE(fresh.Admits(1e9, 200));
}

TEST(Admission, RefusesASessionThatWouldTakeTheTickOverTheTarget) {
  // 20 ms for a cost of 10,000: 2 us a unit; the tick is 40 ms.
  Admission admission(absl::Milliseconds(40), 0.8);
  admission.ObserveStep(absl::Milliseconds(20), 10000);
  EXPECT_DOUBLE_EQ(admission.TickFraction(10000), 0.5);
  EXPECT_TRUE(admission.Admits(10000, 5000));   // 30 ms of 40: 0.75
  EXPECT_FALSE(admission.Admits(10000, 7000));  // 34 ms: 0.85
  EXPECT_TRUE(admission.Admits(15000, 1000));   // 32 ms: exactly 0.8
}

TEST(Admission, FollowsTheMeasurementsAndIgnoresTinyPasses) {
  Admission admission(absl::Milliseconds(40), 0.8);
  admission.ObserveStep(absl::Milliseconds(20), 10000);
  admission.ObserveStep(absl::Milliseconds(30), 10);  // too small to count
  EXPECT_DOUBLE_EQ(admission.TickFraction(10000), 0.5);
  // The machine got slower (another job): the estimate moves towards it.
  for (int i = 0; i < 500; ++i)
    admission.ObserveStep(absl::Milliseconds(40), 10000);
  EXPECT_NEAR(admission.TickFraction(10000), 1.0, 0.01);
  EXPECT_FALSE(admission.Admits(10000, 100));
}

}  // namespace
}  // namespace stylemotion::server
