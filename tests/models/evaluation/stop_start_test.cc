// How the real clips start and stop (models/evaluation/stop_start.h): every
// clip of the eight default styles begins standing, steps off and reaches its
// cruising speed; most end by slowing to a stand (three captures end while
// the subject still shuffles at 0.1-0.25 m/s). Then the served side: the
// default HFCRBM told to stop, stand and start meets issue 24's targets, in
// a style and in the blend whose legs lag its root most (march+quickwalk).
#include "models/evaluation/stop_start.h"

#include <cstdio>
#include <memory>
#include <string>

#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "models/io/model_file.h"
#include "tests/models/evaluation/eval_test_util.h"
#include "tests/models/test_util.h"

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

TEST(StopStartServed, StopsStandsStillAndStartsAgainInTime) {
  auto loaded = ReadModelFile(stylemotion::testing::SourceDir() +
                              "/models/trained/default_hfcrbm.smm");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  const auto model = std::make_shared<const StyleModel>(*std::move(loaded));
  const Judge& judge = testing::DefaultJudge();
  const std::vector<double> real_jerk =
      RealStandingJerk(judge.clips(), judge.measure_settings());
  ASSERT_GE(real_jerk.size(), 5u);
  for (const char* style : {"sadwalk=1", "march=0.5,quickwalk=0.5"}) {
    auto run = StopAndStart(model, style, judge.measure_settings());
    ASSERT_TRUE(run.ok()) << run.status();
    std::printf(
        "%s: still %.2f s after the stop; standing: %.3f m/s, skating %.2f "
        "cm/s, foot lift %.1f cm, jerk %.3g (real median %.3g); first step "
        "%.2f s, pace %.2f s after the start\n",
        style, run->stop_to_still_seconds, run->standing_root_speed,
        100 * run->standing_skating, 100 * run->standing_foot_lift,
        run->standing_jerk, Median(real_jerk), run->start_to_moving_seconds,
        run->start_to_cruise_seconds);
    EXPECT_TRUE(run->stopped_event && run->started_event) << style;
    EXPECT_GT(run->walking_speed, 0.5) << style;
    EXPECT_LE(run->stop_to_still_seconds, 1.5) << style;
    EXPECT_LT(run->standing_skating, 0.01) << style;
    EXPECT_LT(run->standing_foot_lift, kContactHeightMetres) << style;
    EXPECT_LE(run->standing_jerk, Median(real_jerk)) << style;
    EXPECT_LE(run->start_to_moving_seconds, 0.5) << style;
    EXPECT_LE(run->start_to_cruise_seconds, 2.0) << style;
  }
}

}  // namespace
}  // namespace stylemotion::evaluation
