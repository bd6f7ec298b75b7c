// The committed default models generate walking in every style: 20 s per
// one-hot style stay finite, keep the leg motion of that style's training clip
// and its gait period.
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "gtest/gtest.h"
#include "models/evaluation/motion_metrics.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/mocap/amc.h"
#include "models/mocap/skeleton.h"
#include "models/motion/preprocessing.h"
#include "models/train/training_data.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

std::shared_ptr<const StyleModel> LoadDefault(const std::string& name) {
  auto model = ReadModelFile(testing::SourceDir() + "/models/trained/" + name);
  EXPECT_TRUE(model.ok()) << model.status();
  return model.ok() ? std::make_shared<const StyleModel>(*std::move(model))
                    : nullptr;
}

// Trial file of each style, from the model's provenance ("105_19.amc ...
// style=march").
std::string TrialOf(const StyleModel& model, const std::string& style) {
  for (const std::string& line : model.provenance.data_files) {
    if (line.find(" style=" + style + " ") != std::string::npos)
      return line.substr(0, 6);
  }
  return "";
}

struct Reference {
  double leg_std = 0;
  double period = 0;
};

// The style's training clip, measured the way the model saw it: 30 fps, steady
// walking.
Reference MeasureTrainingClip(const StyleModel& model,
                              const std::string& trial) {
  auto motion =
      mocap::ReadAmc(testing::DataDir() + "/" + trial + ".amc", model.skeleton);
  EXPECT_TRUE(motion.ok()) << motion.status();
  const MatrixD poses =
      DropFrames(mocap::AmcToPoses(model.skeleton, *motion), 4);
  const auto ranges =
      SteadyWalkingRanges(PosesToBodyCentred(poses), model.fps, {});
  EXPECT_FALSE(ranges.empty());
  MatrixD steady(0, poses.cols());
  FrameRange longest;
  for (const FrameRange& r : ranges) {
    steady.conservativeResize(steady.rows() + r.end - r.begin, Eigen::NoChange);
    steady.bottomRows(r.end - r.begin) =
        poses.middleRows(r.begin, r.end - r.begin);
    if (r.end - r.begin > longest.end - longest.begin) longest = r;
  }
  Reference ref;
  ref.leg_std = LegJointStd(model.skeleton, steady);
  const MatrixD run =
      poses.middleRows(longest.begin, longest.end - longest.begin);
  ref.period =
      DominantGaitPeriod(GaitSignal(model.skeleton, run), model.fps, 0.5,
                         std::min(2.5, 0.5 * run.rows() / model.fps))
          .seconds;
  return ref;
}

class DefaultHfcrbmStyles : public ::testing::TestWithParam<int> {};

TEST_P(DefaultHfcrbmStyles, OneHotStyleGeneratesTwentySecondsOfItsWalk) {
  static auto model = LoadDefault("default_hfcrbm.smm");
  ASSERT_NE(model, nullptr);
  const int style = GetParam();
  ASSERT_LT(style, model->num_styles());
  const std::string name = model->style_names[style];
  GeneratorOptions options;
  options.mode = InterpolationMode::kMultiPath;
  options.style.assign(model->num_styles(), 0.0f);
  options.style[style] = 1.0f;
  options.seed_clip = name;
  options.rng_seed = 1;
  auto generator = Generator::Create(model, options);
  ASSERT_TRUE(generator.ok()) << generator.status();
  const int frames = static_cast<int>(20 * model->fps);
  MatrixD poses(frames, model->skeleton.pose_size());
  GeneratedFrame frame;
  for (int t = 0; t < frames; ++t) {
    (*generator)->Step(&frame);
    for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frame.pose[c];
  }
  ASSERT_TRUE(poses.allFinite()) << name;

  const Reference ref = MeasureTrainingClip(*model, TrialOf(*model, name));
  ASSERT_GT(ref.period, 0) << name;
  const double leg_std = LegJointStd(model->skeleton, poses);
  EXPECT_GE(leg_std, 0.5 * ref.leg_std) << name << ": legs nearly frozen";
  EXPECT_LE(leg_std, 2.0 * ref.leg_std) << name << ": legs flail";
  const GaitPeriod gait =
      DominantGaitPeriod(GaitSignal(model->skeleton, poses), model->fps);
  EXPECT_NEAR(gait.seconds, ref.period, 0.15 * ref.period)
      << name << ": gait period " << gait.seconds << " s vs training "
      << ref.period << " s (autocorrelation peak " << gait.peak << ")";
  RecordProperty("style", name);
  RecordProperty("leg_std_ratio", std::to_string(leg_std / ref.leg_std));
  RecordProperty("period_ratio", std::to_string(gait.seconds / ref.period));
}

INSTANTIATE_TEST_SUITE_P(EveryStyle, DefaultHfcrbmStyles,
                         ::testing::Range(0, 8));

TEST(DefaultModels, LoadWithTheirDocumentedShapes) {
  auto hfcrbm = LoadDefault("default_hfcrbm.smm");
  auto fcrbm = LoadDefault("default_fcrbm.smm");
  ASSERT_NE(hfcrbm, nullptr);
  ASSERT_NE(fcrbm, nullptr);
  EXPECT_EQ(hfcrbm->bottom.num_hidden(), 360);
  EXPECT_EQ(hfcrbm->fcrbm.num_hidden(), 360);
  EXPECT_TRUE(hfcrbm->bottom.reduced());
  EXPECT_EQ(fcrbm->fcrbm.num_hidden(), 600);
  EXPECT_EQ(hfcrbm->num_styles(), 8);
  EXPECT_GE(hfcrbm->FindStyle("march"), 0);
  EXPECT_GE(hfcrbm->FindStyle("quickwalk"), 0);
  EXPECT_EQ(hfcrbm->style_names, fcrbm->style_names);
}

// The server and stylemotion-generate start from the same clip when none is
// named: the one of the first style with weight > 0.
TEST(DefaultModels, TheDefaultSeedClipIsTheFirstWeightedStyles) {
  auto model = LoadDefault("default_hfcrbm.smm");
  ASSERT_NE(model, nullptr);
  std::vector<float> style(model->num_styles(), 0.0f);
  style[model->FindStyle("sadwalk")] = 0.4f;
  style[model->FindStyle("machowalk")] = 0.6f;
  const SeedClip* clip = model->DefaultSeedClip(style);
  ASSERT_NE(clip, nullptr);
  EXPECT_EQ(clip->name, "sadwalk");
  StyleModel without_clips = *model;
  without_clips.seed_clips.clear();
  EXPECT_EQ(without_clips.DefaultSeedClip(style), nullptr);
}

// A resumed stream (GeneratorOptions::continued_poses) goes on from the served
// frames it is given: its first frame follows their last as the next served
// frame does, with no jump back to the origin and no stall while the
// smoothing window fills.
TEST(DefaultModels, AStreamContinuedFromItsServedFramesGoesOnSmoothly) {
  auto model = LoadDefault("default_hfcrbm.smm");
  ASSERT_NE(model, nullptr);
  GeneratorOptions options;
  options.style.assign(model->num_styles(), 0.0f);
  options.style[model->FindStyle("march")] = 1.0f;
  options.seed_clip = "march";
  options.foot_contact_cleanup = true;
  options.rng_seed = 3;
  auto first = Generator::Create(model, options);
  ASSERT_TRUE(first.ok()) << first.status();
  constexpr int kServed = 60;
  MatrixD served(kServed, model->skeleton.pose_size());
  GeneratedFrame frame;
  std::vector<std::vector<Vec3>> joints;
  for (int t = 0; t < kServed; ++t) {
    (*first)->Step(&frame);
    for (int c = 0; c < served.cols(); ++c) served(t, c) = frame.pose[c];
    joints.push_back(
        mocap::JointWorldPositions(model->skeleton, frame.pose.data()));
  }
  auto largest_step = [](const std::vector<Vec3>& a,
                         const std::vector<Vec3>& b) {
    double largest = 0;
    for (size_t j = 0; j < a.size(); ++j)
      largest = std::max(largest, (a[j] - b[j]).norm());
    return largest;
  };
  double served_step = 0, served_root = 0;
  for (int t = kServed - 30; t < kServed; ++t) {
    served_step = std::max(served_step, largest_step(joints[t - 1], joints[t]));
    served_root += (joints[t][0] - joints[t - 1][0]).norm() / 30;
  }

  GeneratorOptions resumed = options;
  resumed.rng_seed = 4;
  resumed.seed_frames =
      NormalizeFeatures(model->features, PosesToBodyCentred(served));
  resumed.continued_poses = served;
  auto second = Generator::Create(model, resumed);
  ASSERT_TRUE(second.ok()) << second.status();
  std::vector<Vec3> previous = joints.back();
  double resumed_root = 0;
  for (int t = 0; t < 4; ++t) {
    (*second)->Step(&frame);
    EXPECT_EQ(frame.index, t);
    const std::vector<Vec3> now =
        mocap::JointWorldPositions(model->skeleton, frame.pose.data());
    EXPECT_LE(largest_step(previous, now), 1.25 * served_step) << "frame " << t;
    resumed_root += (now[0] - previous[0]).norm() / 4;
    previous = now;
  }
  EXPECT_GT(resumed_root, 0.5 * served_root);  // walking on, not standing

  // Without continued_poses the stream starts at the origin instead.
  resumed.continued_poses.resize(0, 0);
  auto fresh = Generator::Create(model, resumed);
  ASSERT_TRUE(fresh.ok());
  (*fresh)->Step(&frame);
  EXPECT_GT((mocap::JointWorldPositions(model->skeleton, frame.pose.data())[0] -
             joints.back()[0])
                .norm(),
            1.0);
}

}  // namespace
}  // namespace stylemotion
