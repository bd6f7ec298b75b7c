// How the real clips start and stop (models/evaluation/stop_start.h): every
// clip of the eight default styles begins standing, steps off and reaches its
// cruising speed; most end by slowing to a stand (three captures end while
// the subject still shuffles at 0.1-0.25 m/s). The figures printed here are
// the real-motion side of issue 24's stop and start targets.
#include "models/evaluation/stop_start.h"

#include <cstdio>
#include <string>

#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

TEST(StopStartOfRealClips, ClipsStartAndStopWithinAFewSeconds) {
  const RealClips& clips = testing::DefaultClips();
  ASSERT_EQ(clips.num_styles(), 8);
  int stops = 0;
  std::printf(
      "| style | start: to moving (s) | start: to 0.9 cruise (s) | "
      "stop: 0.9 cruise to still (s) | standing root speed (m/s) |\n");
  for (const RealClip& clip : clips.clips) {
    const StopStartFigures f = MeasureStopStart(clip, clips.fps);
    std::printf("| %s | %.2f | %.2f | %s | %.3f |\n", clip.style.c_str(),
                f.start_to_moving_seconds, f.start_to_cruise_seconds,
                f.has_stop
                    ? absl::StrFormat("%.2f", f.stop_to_still_seconds).c_str()
                    : "no stand at the end",
                f.standing_root_speed);
    EXPECT_TRUE(f.has_start) << clip.style;
    EXPECT_GT(f.start_to_moving_seconds, 0) << clip.style;
    EXPECT_LT(f.start_to_moving_seconds, 2) << clip.style;
    EXPECT_GT(f.start_to_cruise_seconds, f.start_to_moving_seconds)
        << clip.style;
    EXPECT_LT(f.start_to_cruise_seconds, 4) << clip.style;
    EXPECT_LT(f.standing_root_speed, kStillSpeed) << clip.style;
    if (!f.has_stop) continue;
    ++stops;
    EXPECT_GT(f.stop_to_still_seconds, 0) << clip.style;
    EXPECT_LT(f.stop_to_still_seconds, 4) << clip.style;
  }
  EXPECT_GE(stops, 5);
}

}  // namespace
}  // namespace stylemotion::evaluation
