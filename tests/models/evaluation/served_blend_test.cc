// What a client gets by default (issue 22): the served 50/50 march+quickwalk
// blend of the default HFCRBM, multi-path, as the server streams it (the
// generator with the foot-contact cleanup's defaults), measured with the
// judge's own measures against the real linear blend of the two clips: its
// pace, its heading and how much it shakes.
#include <cmath>
#include <cstdio>
#include <memory>

#include "gtest/gtest.h"
#include "models/evaluation/judge.h"
#include "models/evaluation/motion_measures.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "tests/models/evaluation/eval_test_util.h"

namespace stylemotion::evaluation {
namespace {

TEST(ServedBlend,
     MarchQuickwalkWalksAtTheRealBlendsPaceGoesStraightAndIsSteady) {
  auto model = ReadSharedModelFile(stylemotion::testing::SourceDir() +
                                   "/models/trained/default_hfcrbm.smm");
  ASSERT_TRUE(model.ok()) << model.status();
  const Judge& judge = testing::DefaultJudge();
  const int march = judge.clips().Find("march");
  const int quickwalk = judge.clips().Find("quickwalk");
  ASSERT_GE(march, 0);
  ASSERT_GE(quickwalk, 0);
  const double real = judge.Expectation(march, quickwalk, 0.5).net_speed;
  // The two real clips' jitter, as the judge's Verdict::jitter_ratio.
  const double real_jitter =
      0.5 * (judge.reference(march).jitter + judge.reference(quickwalk).jitter);
  const int frames =
      static_cast<int>(std::lround(kWindowSeconds * judge.clips().fps));
  for (uint64_t seed : {1, 2, 3}) {
    GeneratorOptions options;
    options.mode = InterpolationMode::kMultiPath;
    options.style.assign((*model)->num_styles(), 0.0f);
    options.style[(*model)->FindStyle("march")] = 0.5f;
    options.style[(*model)->FindStyle("quickwalk")] = 0.5f;
    options.seed_clip = "march";
    options.rng_seed = seed;
    options.foot_contact_cleanup = true;  // the server's default
    auto generator = Generator::Create(*model, options);
    ASSERT_TRUE(generator.ok()) << generator.status();
    MatrixD poses(frames, (*model)->skeleton.pose_size());
    GeneratedFrame frame;
    for (int t = 0; t < frames; ++t) {
      (*generator)->Step(&frame);
      for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frame.pose[c];
    }
    const double speed = NetWalkingSpeed(poses, judge.clips().fps).speed;
    const double drift = HeadingDrift(poses, judge.clips().fps);
    const double jitter =
        Jitter((*model)->skeleton, poses, judge.clips().fps) / real_jitter;
    std::printf(
        "seed %d: net speed %.2f m/s (%.2f of the real blend's %.2f), "
        "heading drift %.2f deg/s, jitter %.2fx the real clips'\n",
        static_cast<int>(seed), speed, speed / real, real, drift, jitter);
    EXPECT_GE(speed, 0.8 * real) << "seed " << seed;
    EXPECT_LE(drift, 4.0) << "seed " << seed;
    // Issue 22's target is 1.3x in the median over every pair; this pair
    // measures 1.6x smoothed, 4.4-4.5x unsmoothed (docs/EVALUATION.md).
    EXPECT_LE(jitter, 2.0) << "seed " << seed;
  }
}

}  // namespace
}  // namespace stylemotion::evaluation
