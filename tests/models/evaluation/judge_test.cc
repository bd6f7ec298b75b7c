// The judge passes real walking and fails deliberately broken versions of it on
// the criterion each one breaks (issue 4, "The judge is tested").
#include "models/evaluation/judge.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "gtest/gtest.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Window {
  int style = 0;
  MatrixD poses;
};

// The 10 s walking windows of every clip, every `hop_seconds`.
std::vector<Window> RealWindows(double hop_seconds) {
  const RealClips& clips = testing::DefaultClips();
  const int length = static_cast<int>(std::lround(kWindowSeconds * clips.fps));
  const int hop = static_cast<int>(std::lround(hop_seconds * clips.fps));
  std::vector<Window> windows;
  for (int s = 0; s < clips.num_styles(); ++s) {
    const MatrixD& poses = clips.clips[s].poses();
    for (int start :
         WalkingWindows(poses, clips.fps, length, hop, kWalkingSpeedFraction)) {
      windows.push_back({s, poses.middleRows(start, length)});
    }
  }
  return windows;
}

TEST(Judge, PassesAtLeast95PercentOfRealWalkingWindows) {
  const Judge& judge = testing::DefaultJudge();
  const std::vector<Window> windows = RealWindows(kReferenceHopSeconds);
  ASSERT_GE(windows.size(), 100u);
  int passed = 0;
  std::vector<int> style_windows(8, 0), style_passed(8, 0);
  for (const Window& w : windows) {
    const Verdict v = judge.Evaluate(w.poses, w.style, w.style);
    ++style_windows[w.style];
    if (v.success()) {
      ++passed;
      ++style_passed[w.style];
    } else {
      std::printf("%s window fails: %s\n",
                  judge.clips().clips[w.style].style.c_str(),
                  v.FailureSummary().c_str());
    }
  }
  for (int s = 0; s < 8; ++s) {
    std::printf("%-10s %2d/%2d windows pass\n",
                judge.clips().clips[s].style.c_str(), style_passed[s],
                style_windows[s]);
    EXPECT_GT(style_windows[s], 0);
  }
  EXPECT_GE(passed, 0.95 * windows.size())
      << passed << " of " << windows.size() << " real windows pass";
}

// Applies `breaker` to real windows (one every 2 s) and expects the verdict to
// fail `criterion` (1-4) for every one of them.
void ExpectBrokenWindowsFail(
    const std::function<MatrixD(const MatrixD&, int style)>& breaker,
    int criterion,
    const std::function<std::pair<int, int>(int style)>& styles = [](int s) {
      return std::make_pair(s, s);
    }) {
  const Judge& judge = testing::DefaultJudge();
  const std::vector<Window> windows = RealWindows(2.0);
  ASSERT_FALSE(windows.empty());
  for (const Window& w : windows) {
    const auto [a, b] = styles(w.style);
    const Verdict v = judge.Evaluate(breaker(w.poses, w.style), a, b);
    const bool pass[] = {v.c1, v.c2, v.c3, v.c4};
    EXPECT_FALSE(pass[criterion - 1]) << judge.clips().clips[w.style].style
                                      << " broken window passes C" << criterion;
  }
}

TEST(Judge, FailsAFrozenPoseOnC3) {
  ExpectBrokenWindowsFail(
      [](const MatrixD& poses, int) {
        MatrixD frozen = poses;
        for (int t = 0; t < frozen.rows(); ++t) frozen.row(t) = poses.row(0);
        return frozen;
      },
      3);
}

TEST(Judge, FailsAmplitudeTimesThreeOnC1) {
  ExpectBrokenWindowsFail(
      [](const MatrixD& poses, int) {
        return testing::ScaleJointSwing(poses, 3);
      },
      1);
}

TEST(Judge, FailsWhiteNoiseJitterOnC3) {
  ExpectBrokenWindowsFail(
      [](const MatrixD& poses, int style) {
        std::mt19937 rng(17 + style);
        std::normal_distribution<double> noise(0, 1.0 * kPi / 180);  // 1 degree
        MatrixD out = poses;
        for (int t = 0; t < out.rows(); ++t) {
          for (int c = 6; c < out.cols(); ++c) out(t, c) += noise(rng);
        }
        return out;
      },
      3);
}

TEST(Judge, FailsALiftedClipOnC2) {
  ExpectBrokenWindowsFail(
      [](const MatrixD& poses, int) {
        MatrixD out = poses;
        out.col(1).array() += 0.5;
        return out;
      },
      2);
}

TEST(Judge, FailsAWrongStyleJudgedAsABlendOfTwoOthersOnC4) {
  ExpectBrokenWindowsFail(
      [](const MatrixD& poses, int) { return poses; }, 4,
      [](int s) { return std::make_pair((s + 1) % 8, (s + 2) % 8); });
}

TEST(Judge, FailsNonFiniteClipsOnEveryCriterion) {
  const Judge& judge = testing::DefaultJudge();
  MatrixD poses = RealWindows(5.0)[0].poses;
  poses(100, 30) = std::nan("");
  const Verdict v = judge.Evaluate(poses, 0, 0);
  EXPECT_FALSE(v.c1 || v.c2 || v.c3 || v.c4);
}

TEST(Judge, ReferencesComeFromEveryStyle) {
  const Judge& judge = testing::DefaultJudge();
  for (int s = 0; s < 8; ++s) {
    const StyleReference& ref = judge.reference(s);
    EXPECT_GT(ref.windows, 0);
    EXPECT_GT(ref.gait_period, 0.5);
    EXPECT_GT(ref.mean_speed, 0.2);
    EXPECT_GT(ref.leg_std, 0);
  }
}

}  // namespace
}  // namespace stylemotion::evaluation
