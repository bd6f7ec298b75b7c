// The eight default styles' real clips and a judge built on them, shared by the
// evaluation tests (built once per test binary).
#ifndef STYLEMOTION_TESTS_MODELS_EVALUATION_EVAL_TEST_UTIL_H_
#define STYLEMOTION_TESTS_MODELS_EVALUATION_EVAL_TEST_UTIL_H_

#include <memory>

#include "gtest/gtest.h"
#include "models/evaluation/judge.h"
#include "models/evaluation/real_clips.h"
#include "models/train/training_data.h"
#include "tests/models/test_util.h"

namespace stylemotion::evaluation::testing {

inline constexpr char kDefaultStyleClips[] =
    "105_19=march,105_17=quickwalk,105_10=slowwalk,105_13=sadwalk,"
    "105_30=sexywalk,105_33=machowalk,105_20=shywalk,105_29=normalwalk";

inline const RealClips& DefaultClips() {
  static const RealClips* clips = [] {
    auto parsed = ParseStyleClips(kDefaultStyleClips);
    EXPECT_TRUE(parsed.ok()) << parsed.status();
    auto loaded = LoadRealClips(stylemotion::testing::DataDir(), *parsed);
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    return new RealClips(loaded.ok() ? *std::move(loaded) : RealClips{});
  }();
  return *clips;
}

// The two NormalWalk takes (105_29, 105_34).
inline const TakePair& Takes() {
  static const TakePair* takes = [] {
    auto loaded = LoadTakePair(stylemotion::testing::DataDir());
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    return new TakePair(loaded.ok() ? *std::move(loaded) : TakePair{});
  }();
  return *takes;
}

inline const Judge& DefaultJudge() {
  static const Judge* judge = [] {
    auto created = Judge::Create(DefaultClips(), Takes());
    EXPECT_TRUE(created.ok()) << created.status();
    return created.ok() ? created->release() : nullptr;
  }();
  return *judge;
}

// Every bone's exp-map channels swing `factor` as far about their mean (root
// channels untouched).
inline MatrixD ScaleJointSwing(const MatrixD& poses, double factor) {
  MatrixD out = poses;
  for (int c = 6; c < poses.cols(); ++c) {
    const double mean = poses.col(c).mean();
    out.col(c) = (poses.col(c).array() - mean) * factor + mean;
  }
  return out;
}

}  // namespace stylemotion::evaluation::testing

#endif  // STYLEMOTION_TESTS_MODELS_EVALUATION_EVAL_TEST_UTIL_H_
