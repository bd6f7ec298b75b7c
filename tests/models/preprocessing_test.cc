#include "models/motion/preprocessing.h"

#include <algorithm>
#include <cmath>

#include "gtest/gtest.h"
#include "models/mocap/amc.h"
#include "models/mocap/skeleton.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

using testing::DataDir;

struct Clip {
  mocap::Skeleton skeleton;
  MatrixD poses;
};

Clip LoadClip(const std::string& trial) {
  Clip clip;
  auto skeleton = mocap::ReadAsf(DataDir() + "/105.asf");
  EXPECT_TRUE(skeleton.ok()) << skeleton.status();
  clip.skeleton = *skeleton;
  auto motion = mocap::ReadAmc(DataDir() + "/" + trial + ".amc", clip.skeleton);
  EXPECT_TRUE(motion.ok()) << motion.status();
  clip.poses = mocap::AmcToPoses(clip.skeleton, *motion);
  return clip;
}

double MaxJointDistance(const mocap::Skeleton& skeleton, const MatrixD& a,
                        const MatrixD& b) {
  double worst = 0;
  for (int t = 0; t < a.rows(); ++t) {
    const auto pa = mocap::JointWorldPositions(skeleton, a.row(t).data());
    const auto pb = mocap::JointWorldPositions(skeleton, b.row(t).data());
    for (size_t j = 0; j < pa.size(); ++j)
      worst = std::max(worst, (pa[j] - pb[j]).norm());
  }
  return worst;
}

class PreprocessingRoundTrip
    : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(PreprocessingRoundTrip, FeaturesReproduceJointWorldPositions) {
  const auto [trial, drop_rate] = GetParam();
  const Clip clip = LoadClip(trial);
  const MatrixD poses = DropFrames(clip.poses, drop_rate);
  const MatrixD body = PosesToBodyCentred(poses);
  auto spec = FitFeatureSpec({body});
  ASSERT_TRUE(spec.ok()) << spec.status();
  // One-DOF joints keep two exp-map components at exactly zero: those are
  // dropped.
  EXPECT_LT(spec->num_features(), body.cols());
  const Matrix features = NormalizeFeatures(*spec, body);
  const MatrixD restored = BodyCentredToPoses(
      DenormalizeFeatures(*spec, features), InitialRootState(poses));
  // Single-precision features, with the root integrated over the whole clip.
  EXPECT_LT(MaxJointDistance(clip.skeleton, poses, restored), 2e-3) << trial;
}

INSTANTIATE_TEST_SUITE_P(RealClips, PreprocessingRoundTrip,
                         ::testing::Values(std::make_tuple("105_19", 1),
                                           std::make_tuple("105_19", 4),
                                           std::make_tuple("105_17", 4),
                                           std::make_tuple("105_13", 4)));

TEST(Preprocessing, BodyCentredRoundTripIsExactInDoublePrecision) {
  const Clip clip = LoadClip("105_29");
  const MatrixD poses = DropFrames(clip.poses, 4);
  const MatrixD restored =
      BodyCentredToPoses(PosesToBodyCentred(poses), InitialRootState(poses));
  EXPECT_LT(MaxJointDistance(clip.skeleton, poses, restored), 1e-6);
}

TEST(Preprocessing, DropFramesKeepsEveryNthFrameFromThePhase) {
  MatrixD frames(10, 1);
  for (int i = 0; i < 10; ++i) frames(i, 0) = i;
  const MatrixD kept = DropFrames(frames, 4, 1);
  ASSERT_EQ(kept.rows(), 3);
  EXPECT_EQ(kept(0, 0), 1);
  EXPECT_EQ(kept(2, 0), 9);
}

TEST(Preprocessing, FitFeatureSpecRejectsNonFiniteAndEmptyInput) {
  EXPECT_FALSE(FitFeatureSpec({}).ok());
  MatrixD bad = MatrixD::Ones(5, 3);
  bad(2, 1) = std::nan("");
  EXPECT_FALSE(FitFeatureSpec({bad}).ok());
}

TEST(TrainingData, CutsStandingAndTurnsIntoStraightWalkingRuns) {
  const Clip clip = LoadClip("105_19");
  const MatrixD body = PosesToBodyCentred(DropFrames(clip.poses, 4));
  const auto ranges = SteadyWalkingRanges(body, 30, TrainingDataOptions{});
  ASSERT_GE(ranges.size(), 2u);  // at least two passes across the room
  // The first ~2 s are standing: no run starts there.
  EXPECT_GT(ranges.front().begin, 30);
  for (const auto& r : ranges) {
    double turned = 0;
    for (int t = r.begin; t < r.end; ++t) turned += body(t, 2);
    EXPECT_LT(std::abs(turned) * 180 / 3.14159, 45)
        << "run " << r.begin << "-" << r.end;
    EXPECT_GE(r.end - r.begin, 60);
  }
}

TEST(TrainingData, LoadsLabelledNormalisedSequencesAndSeeds) {
  const TrainingData& data = testing::TwoStyleData();
  ASSERT_EQ(data.style_names.size(), 2u);
  EXPECT_EQ(data.style_names[0], "march");
  EXPECT_DOUBLE_EQ(data.fps, 30);
  EXPECT_GE(data.sequences.sequences.size(),
            8u);  // several runs x 4 phases x 2 styles
  ASSERT_EQ(data.seed_clips.size(), 2u);
  EXPECT_EQ(data.seed_clips[1].name, "quickwalk");
  EXPECT_GE(data.seed_clips[1].frames.rows(), 60);
  for (const Matrix& s : data.sequences.sequences) ASSERT_TRUE(s.allFinite());
}

TEST(TrainingData, RootVelocityWeightScalesOnlyTheVelocityFeatures) {
  auto clips = ParseStyleClips("105_19=march");
  ASSERT_TRUE(clips.ok());
  TrainingDataOptions options;
  auto plain = LoadTrainingData(DataDir(), *clips, options);
  options.root_velocity_weight = 3;
  auto weighted = LoadTrainingData(DataDir(), *clips, options);
  ASSERT_TRUE(plain.ok() && weighted.ok());
  const FeatureSpec& p = plain->features;
  const FeatureSpec& w = weighted->features;
  ASSERT_EQ(p.kept_channels, w.kept_channels);
  int velocities = 0;
  for (int k = 0; k < p.num_features(); ++k) {
    const int channel = p.kept_channels[k];
    const bool velocity = channel >= 2 && channel <= 4;
    velocities += velocity;
    EXPECT_FLOAT_EQ(w.stddev[k], velocity ? p.stddev[k] / 3 : p.stddev[k]) << k;
    EXPECT_FLOAT_EQ(w.mean[k], p.mean[k]) << k;
    // The features themselves: 3x the plain ones on velocity channels.
    const Matrix& ps = plain->sequences.sequences[0];
    const Matrix& ws = weighted->sequences.sequences[0];
    EXPECT_NEAR(ws(10, k), (velocity ? 3 : 1) * ps(10, k), 1e-4) << k;
  }
  EXPECT_EQ(velocities, 3);
  for (double bad : {0.0, -1.0, 1000.0, std::nan("")}) {
    options.root_velocity_weight = bad;
    auto refused = LoadTrainingData(DataDir(), *clips, options);
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument)
        << bad;
  }
}

// Names are stored as the style lists that select them are parsed: stripped.
TEST(TrainingData, StyleClipNamesAreStripped) {
  auto clips = ParseStyleClips("105_19 = march , 105_17=\tquickwalk");
  ASSERT_TRUE(clips.ok()) << clips.status();
  ASSERT_EQ(clips->size(), 2u);
  EXPECT_EQ((*clips)[0].trial, "105_19");
  EXPECT_EQ((*clips)[0].style, "march");
  EXPECT_EQ((*clips)[1].style, "quickwalk");
}

TEST(TrainingData, RejectsADropRateAboveTheSourceRate) {
  auto clips = ParseStyleClips("105_19=march");
  ASSERT_TRUE(clips.ok());
  TrainingDataOptions options;
  options.drop_rate = 2147483647;
  auto data = LoadTrainingData(DataDir(), *clips, options);
  EXPECT_EQ(data.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(data.status().message().find("drop_rate = 2147483647"),
            std::string::npos)
      << data.status();
}

TEST(TrainingData, RejectsUnknownTrialsAndBadSpecs) {
  EXPECT_FALSE(ParseStyleClips("105_19").ok());
  EXPECT_FALSE(ParseStyleClips("105_19=march,105_17=march").ok());
  auto clips = ParseStyleClips("105_99=nothing");
  ASSERT_TRUE(clips.ok());
  auto data = LoadTrainingData(DataDir(), *clips);
  EXPECT_FALSE(data.ok());
  EXPECT_NE(data.status().message().find("105_99"), std::string::npos)
      << data.status();
}

}  // namespace
}  // namespace stylemotion
