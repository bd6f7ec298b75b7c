// The gates of judge v2 (issue 21): before the judge scores any model, its
// criteria must pass real motion (real linear blends, a take it was not
// trained on) and fail motion that lacks what they check (one style alone
// judged as a blend, a root that does not travel as far as the legs walk,
// damped cues). Each test prints its figure; docs/EVALUATION.md records them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "models/evaluation/animation_blend.h"
#include "models/evaluation/judge.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

struct Clip {
  int a = 0, b = 0;
  MatrixD poses;
};

int JudgedFrames() {
  return static_cast<int>(
      std::lround(kWindowSeconds * testing::DefaultClips().fps));
}

// The 56 real 50/50 linear blends: every ordered pair, starting at cycle 0
// (the experiment's animation-blending row, seed 1).
const std::vector<Clip>& RealBlends() {
  static const std::vector<Clip>* blends = [] {
    const RealClips& clips = testing::DefaultClips();
    auto* out = new std::vector<Clip>;
    for (int a = 0; a < clips.num_styles(); ++a) {
      for (int b = 0; b < clips.num_styles(); ++b) {
        if (a == b) continue;
        AnimationBlendOptions options;
        options.frames = JudgedFrames();
        auto poses = TimeWarpedBlend(clips.skeleton, clips.clips[a],
                                     clips.clips[b], clips.fps, options);
        EXPECT_TRUE(poses.ok()) << poses.status();
        if (poses.ok()) out->push_back({a, b, *std::move(poses)});
      }
    }
    return out;
  }();
  return *blends;
}

// The 10 s walking windows of a real clip, every 2 s.
std::vector<MatrixD> WalkingWindowsOf(const RealClip& clip, double fps) {
  const int length = JudgedFrames();
  std::vector<MatrixD> out;
  for (int start : WalkingWindows(clip.poses(), fps, length,
                                  static_cast<int>(std::lround(2 * fps)),
                                  kWalkingSpeedFraction)) {
    out.push_back(clip.poses().middleRows(start, length));
  }
  return out;
}

double Percent(int part, int whole) { return 100.0 * part / whole; }

bool CheckPasses(const Verdict& v, const std::string& name) {
  for (const Check& c : v.checks) {
    if (c.name == name) return c.pass;
  }
  ADD_FAILURE() << "no check " << name;
  return false;
}

// The root's ground travel scaled about its first frame (0: held still).
MatrixD ScaleTravel(const MatrixD& poses, double factor) {
  MatrixD out = poses;
  for (int c : {0, 2}) {
    out.col(c) = (poses.col(c).array() - poses(0, c)) * factor + poses(0, c);
  }
  return out;
}

// Style s alone, straight: its steady cycles time-warped onto themselves.
MatrixD StyleAlone(int s) {
  const RealClips& clips = testing::DefaultClips();
  AnimationBlendOptions options;
  options.frames = JudgedFrames();
  auto alone = TimeWarpedBlend(clips.skeleton, clips.clips[s], clips.clips[s],
                               clips.fps, options);
  EXPECT_TRUE(alone.ok()) << alone.status();
  return alone.ok() ? *std::move(alone) : MatrixD();
}

TEST(JudgeGates, RealLinearBlendsPass) {
  const Judge& judge = testing::DefaultJudge();
  const std::vector<Clip>& blends = RealBlends();
  ASSERT_EQ(blends.size(), 56u);
  int c4 = 0, speed = 0, c5 = 0, all = 0;
  double lo = 1e9, hi = 0;
  for (const Clip& clip : blends) {
    const Verdict v = judge.Evaluate(clip.poses, clip.a, clip.b);
    lo = std::min(lo, v.net_speed_ratio);
    hi = std::max(hi, v.net_speed_ratio);
    c4 += v.c4;
    speed += CheckPasses(v, "C3.net_speed");
    c5 += v.c5;
    all += v.success();
    if (!v.success()) {
      std::printf("%s x %s: %s\n", judge.clips().clips[clip.a].style.c_str(),
                  judge.clips().clips[clip.b].style.c_str(),
                  v.FailureSummary().c_str());
    }
  }
  const int n = static_cast<int>(blends.size());
  std::printf(
      "GATE real 50/50 linear blends: C4 v2 %.1f%%, C3.net_speed %.1f%%, C5 "
      "%.1f%%, whole judge %.1f%% of %d; net speed %.3f-%.3f of the "
      "expectation\n",
      Percent(c4, n), Percent(speed, n), Percent(c5, n), Percent(all, n), n, lo,
      hi);
  EXPECT_GE(c4, 0.9 * n);
  EXPECT_GE(speed, 0.9 * n);
  EXPECT_GE(c5, 0.9 * n);
  EXPECT_GE(all, 0.85 * n);
}

TEST(JudgeGates, ASecondTakeIsReadAsItsStyle) {
  const Judge& judge = testing::DefaultJudge();
  const RealClips& clips = judge.clips();
  const int normal = clips.Find(kTakeStyle);
  ASSERT_GE(normal, 0);
  const RealClip& take = judge.takes().second;

  int moving = 0, nearest = 0;
  for (const ClassifiedWindow& w :
       judge.style_space().ClassifiedWindows(take.poses())) {
    if (!w.moving) continue;
    ++moving;
    nearest += judge.style_space().NearestStyle(w.position) == normal;
  }
  const std::vector<MatrixD> windows = WalkingWindowsOf(take, clips.fps);
  ASSERT_GE(windows.size(), 3u);
  int c3 = 0, c5 = 0, blend_fails = 0, blend_cases = 0;
  for (const MatrixD& w : windows) {
    const ClipMeasurement m = judge.Measure(w);
    const Verdict v = judge.Decide(m, normal, normal);
    c3 += v.c3;
    c5 += v.c5;
    if (!v.c3 || !v.c5)
      std::printf("105_34 window: %s\n", v.FailureSummary().c_str());
    for (int other = 0; other < clips.num_styles(); ++other) {
      if (other == normal) continue;
      ++blend_cases;
      blend_fails += !judge.Decide(m, normal, other).c4;
    }
  }
  const int n = static_cast<int>(windows.size());
  std::printf(
      "GATE 105_34: nearest normalwalk in %.1f%% of %d moving windows; C3 "
      "passes %d/%d and C5 %d/%d of its 10 s windows as normalwalk; judged as "
      "a blend of normalwalk and another style, %.1f%% of %d fail C4 v2\n",
      Percent(nearest, moving), moving, c3, n, c5, n,
      Percent(blend_fails, blend_cases), blend_cases);
  EXPECT_GE(nearest, 0.85 * moving);
  EXPECT_EQ(c3, n);
  EXPECT_EQ(c5, n);
  EXPECT_GE(blend_fails, 0.95 * blend_cases);
}

// Style a's motion judged as a blend of a and each other style: the fraction
// of cases failing C4 or C5.
double AloneFailRate(const std::vector<std::pair<int, MatrixD>>& clips,
                     const char* what) {
  const Judge& judge = testing::DefaultJudge();
  const int styles = judge.clips().num_styles();
  int fails = 0, cases = 0;
  for (const auto& [a, poses] : clips) {
    const ClipMeasurement m = judge.Measure(poses);
    for (int b = 0; b < styles; ++b) {
      if (b == a) continue;
      ++cases;
      const Verdict v = judge.Decide(m, a, b);
      fails += !v.c4 || !v.c5;
      if (v.c4 && v.c5) {
        std::printf("%s of %s passes as a blend with %s\n", what,
                    judge.clips().clips[a].style.c_str(),
                    judge.clips().clips[b].style.c_str());
      }
    }
  }
  std::printf(
      "GATE one style alone (%s) judged as a blend: %.1f%% of %d fail C4 v2 "
      "or C5\n",
      what, Percent(fails, cases), cases);
  return static_cast<double>(fails) / cases;
}

TEST(JudgeGates, OneStyleAloneIsNotABlend) {
  const RealClips& clips = testing::DefaultClips();
  std::vector<std::pair<int, MatrixD>> straight, recorded;
  for (int s = 0; s < clips.num_styles(); ++s) {
    straight.push_back({s, StyleAlone(s)});
    for (MatrixD& w : WalkingWindowsOf(clips.clips[s], clips.fps)) {
      recorded.push_back({s, std::move(w)});
    }
  }
  EXPECT_GE(AloneFailRate(straight, "its cycles, straight"), 0.95);
  EXPECT_GE(AloneFailRate(recorded, "its recorded 10 s windows"), 0.95);
}

// The straight walks of real motion: the 56 real blends and each style's
// cycles time-warped onto themselves (judged one-hot).
std::vector<Clip> StraightRealClips() {
  const RealClips& clips = testing::DefaultClips();
  std::vector<Clip> out = RealBlends();
  for (int s = 0; s < clips.num_styles(); ++s) {
    out.push_back({s, s, StyleAlone(s)});
  }
  return out;
}

// Every real 10 s walking window (turn-arounds in), judged one-hot.
std::vector<Clip> RealWalkingWindows() {
  const RealClips& clips = testing::DefaultClips();
  std::vector<Clip> out;
  for (int s = 0; s < clips.num_styles(); ++s) {
    for (MatrixD& w : WalkingWindowsOf(clips.clips[s], clips.fps)) {
      out.push_back({s, s, std::move(w)});
    }
  }
  return out;
}

// Applies `breaker` to `clips`; returns the fraction failing `check` (a
// check's name, or "C5" for the criterion).
double BrokenFailRate(const std::vector<Clip>& clips,
                      const std::function<MatrixD(const MatrixD&)>& breaker,
                      const std::string& check) {
  const Judge& judge = testing::DefaultJudge();
  int fails = 0;
  for (const Clip& clip : clips) {
    const Verdict v = judge.Evaluate(breaker(clip.poses), clip.a, clip.b);
    fails += check == "C5" ? !v.c5 : !CheckPasses(v, check);
  }
  return static_cast<double>(fails) / clips.size();
}

// On straight real walks every break fails. Real 10 s windows hold
// turn-arounds and vary in pace by themselves (0.86-1.10 of their style's
// straight walking), so some scaled ones stay inside the band; their figure
// is printed, and most must fail.
TEST(JudgeGates, ARootThatDoesNotTravelAsTheLegsWalkFailsNetSpeed) {
  const std::vector<Clip> straight = StraightRealClips();
  const std::vector<Clip> windows = RealWalkingWindows();
  ASSERT_EQ(straight.size(), 64u);
  for (double factor : {0.0, 0.8, 1.25}) {
    auto scale = [factor](const MatrixD& p) { return ScaleTravel(p, factor); };
    const double on_straight = BrokenFailRate(straight, scale, "C3.net_speed");
    const double on_windows = BrokenFailRate(windows, scale, "C3.net_speed");
    std::printf(
        "GATE root travel x %.2f: %.1f%% of %zu straight real walks and %.1f%% "
        "of %zu real 10 s windows fail C3.net_speed\n",
        factor, 100 * on_straight, straight.size(), 100 * on_windows,
        windows.size());
    EXPECT_EQ(on_straight, 1.0) << "travel x " << factor;
    EXPECT_GE(on_windows, 0.6) << "travel x " << factor;
  }
}

TEST(JudgeGates, DampedCuesFailC5) {
  const double rate = BrokenFailRate(
      RealBlends(),
      [](const MatrixD& p) { return testing::ScaleJointSwing(p, 0.7); }, "C5");
  std::printf("GATE cues damped to 0.7: %.1f%% of the real blends fail C5\n",
              100 * rate);
  EXPECT_GE(rate, 0.75);
}

}  // namespace
}  // namespace stylemotion::evaluation
