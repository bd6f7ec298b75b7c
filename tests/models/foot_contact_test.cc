// Foot-contact cleanup: planted feet stay put, feet in the air leave the
// generated root motion alone, only the root's ground position changes, and on
// the default model it removes most of the skating of generated walks.
#include "models/foot_contact.h"

#include <cmath>
#include <memory>

#include "gtest/gtest.h"
#include "models/generator.h"
#include "models/model_file.h"
#include "models/preprocessing.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

const StyleModel& DefaultHfcrbm() {
  static const std::shared_ptr<const StyleModel> model = [] {
    auto loaded = ReadModelFile(testing::SourceDir() +
                                "/models/trained/default_hfcrbm.smm");
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    return std::make_shared<const StyleModel>(loaded.ok() ? *std::move(loaded)
                                                          : StyleModel{});
  }();
  return *model;
}

std::shared_ptr<const StyleModel> SharedDefaultHfcrbm() {
  return std::shared_ptr<const StyleModel>(&DefaultHfcrbm(),
                                           [](const StyleModel*) {});
}

std::array<Vec3, kFootPoints> FootPointsOf(
    const mocap::Skeleton& skeleton,
    const FootContactCalibration& calibration,
    const double* pose_row) {
  const std::vector<Vec3> joints =
      mocap::JointWorldPositions(skeleton, pose_row);
  std::array<Vec3, kFootPoints> points;
  for (int i = 0; i < kFootPoints; ++i)
    points[i] = joints[calibration.bones[i]];
  return points;
}

// Mean horizontal speed (m/s) of foot points that stay within `height` of their
// ground height over a frame step, as the judge measures skating.
double Skating(const StyleModel& model,
               const FootContactCalibration& calibration,
               const MatrixD& poses,
               double height = 0.03) {
  double sum = 0;
  int count = 0;
  for (int t = 0; t + 1 < poses.rows(); ++t) {
    const auto p =
        FootPointsOf(model.skeleton, calibration, poses.row(t).data());
    const auto q =
        FootPointsOf(model.skeleton, calibration, poses.row(t + 1).data());
    for (int i = 0; i < kFootPoints; ++i) {
      const double limit = calibration.ground_heights[i] + height;
      if (p[i].y() < limit && q[i].y() < limit) {
        sum += std::hypot(q[i].x() - p[i].x(), q[i].z() - p[i].z()) * model.fps;
        ++count;
      }
    }
  }
  return count > 0 ? sum / count : 0;
}

// A real standing-height pose: the first frame of the march seed clip.
MatrixD FirstSeedPose(const StyleModel& model) {
  const SeedClip* clip = model.FindSeedClip("march");
  EXPECT_NE(clip, nullptr);
  const MatrixD poses =
      BodyCentredToPoses(DenormalizeFeatures(model.features, clip->frames));
  return poses.topRows(1);
}

TEST(FootContactTest, CalibratesGroundHeightsOnTheSeedClips) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok()) << calibration.status();
  for (int i = 0; i < kFootPoints; ++i) {
    EXPECT_GE(calibration->bones[i], 1);
    // Joint centres of a foot on CMU's floor (y = 0) sit a few cm above it.
    EXPECT_GT(calibration->ground_heights[i], 0.0) << i;
    EXPECT_LT(calibration->ground_heights[i], 0.12) << i;
  }
}

TEST(FootContactTest, PlantedFeetStayPutWhileTheRootSlides) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok());
  const MatrixD pose = FirstSeedPose(model);
  // The same standing pose with the root sliding 2 cm a frame: every planted
  // foot point would skate at 0.6 m/s.
  MatrixD poses = pose.replicate(20, 1);
  for (int t = 0; t < poses.rows(); ++t) poses(t, 0) += 0.02 * t;
  ASSERT_GT(Skating(model, *calibration, poses), 0.5);
  const MatrixD cleaned = CleanFootContact(model.skeleton, *calibration, poses);
  EXPECT_LT(Skating(model, *calibration, cleaned), 1e-9);
  for (int t = 0; t < poses.rows(); ++t)
    EXPECT_NEAR(cleaned(t, 0), pose(0, 0), 1e-12);
}

TEST(FootContactTest, FeetInTheAirKeepTheGeneratedRootMotion) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok());
  MatrixD poses = FirstSeedPose(model).replicate(10, 1);
  for (int t = 0; t < poses.rows(); ++t) {
    poses(t, 1) += 0.5;  // lifted half a metre
    poses(t, 0) += 0.03 * t;
    poses(t, 2) -= 0.01 * t;
  }
  const MatrixD cleaned = CleanFootContact(model.skeleton, *calibration, poses);
  EXPECT_LT((cleaned - poses).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(FootContactTest, RemovesMostSkatingOfGeneratedWalksAndChangesOnlyTheRoot) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok());
  for (const auto& [a, b] :
       {std::pair<const char*, const char*>{"march", "quickwalk"},
        {"sadwalk", "sexywalk"}}) {
    GeneratorOptions options;
    options.mode = InterpolationMode::kMultiPath;
    options.style.assign(model.num_styles(), 0.0f);
    options.style[model.FindStyle(a)] = 0.5f;
    options.style[model.FindStyle(b)] = 0.5f;
    options.seed_clip = a;
    options.gibbs_iterations = 30;
    auto generator = Generator::Create(SharedDefaultHfcrbm(), options);
    ASSERT_TRUE(generator.ok()) << generator.status();
    MatrixD poses(150, model.skeleton.pose_size());
    GeneratedFrame frame;
    for (int t = 0; t < poses.rows(); ++t) {
      (*generator)->Step(&frame);
      for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frame.pose[c];
    }
    const MatrixD cleaned =
        CleanFootContact(model.skeleton, *calibration, poses);
    const double raw = Skating(model, *calibration, poses);
    const double clean = Skating(model, *calibration, cleaned);
    std::printf(
        "%s x %s: skating raw %.3f m/s, cleaned %.3f m/s\n", a, b, raw, clean);
    EXPECT_LT(clean, 0.5 * raw) << a << " x " << b;
    // Only the root's ground position changes.
    for (int c = 0; c < poses.cols(); ++c) {
      if (c == 0 || c == 2) continue;
      EXPECT_EQ(cleaned.col(c), poses.col(c)) << "column " << c;
    }
    EXPECT_TRUE(cleaned.allFinite());
  }
}

// The generator's option is the same cleanup applied to its raw output, so the
// evaluation's served rows (CleanFootContact of the raw clip) are what the
// server streams.
TEST(FootContactTest, GeneratorOptionEqualsCleaningTheRawOutput) {
  const StyleModel& model = DefaultHfcrbm();
  ASSERT_NE(model.foot_contact, nullptr);
  GeneratorOptions options;
  options.style.assign(model.num_styles(), 0.0f);
  options.style[model.FindStyle("march")] = 0.5f;
  options.style[model.FindStyle("shywalk")] = 0.5f;
  options.seed_clip = "march";
  options.gibbs_iterations = 10;
  options.rng_seed = 7;
  auto raw = Generator::Create(SharedDefaultHfcrbm(), options);
  options.foot_contact_cleanup = true;
  auto clean = Generator::Create(SharedDefaultHfcrbm(), options);
  ASSERT_TRUE(raw.ok() && clean.ok());
  MatrixD raw_poses(60, model.skeleton.pose_size());
  MatrixD clean_poses(60, model.skeleton.pose_size());
  GeneratedFrame frame;
  for (int t = 0; t < 60; ++t) {
    (*raw)->Step(&frame);
    for (int c = 0; c < raw_poses.cols(); ++c) raw_poses(t, c) = frame.pose[c];
    (*clean)->Step(&frame);
    for (int c = 0; c < clean_poses.cols(); ++c)
      clean_poses(t, c) = frame.pose[c];
  }
  EXPECT_EQ(clean_poses,
            CleanFootContact(model.skeleton, *model.foot_contact, raw_poses));
  EXPECT_NE(clean_poses, raw_poses);
}

TEST(FootContactTest, GeneratorRefusesCleanupWithoutFeet) {
  auto model = std::make_shared<StyleModel>(DefaultHfcrbm());
  model->foot_contact = nullptr;  // as for a skeleton without CMU feet
  GeneratorOptions options;
  options.style.assign(model->num_styles(), 0.0f);
  options.style[0] = 1;
  options.seed_clip = model->seed_clips[0].name;
  options.foot_contact_cleanup = true;
  const absl::Status status = Generator::Create(model, options).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition) << status;
  EXPECT_NE(status.message().find("foot"), std::string::npos) << status;
}

TEST(FootContactTest, RejectsSkeletonsWithoutFeetAndModelsWithoutSeeds) {
  StyleModel model = DefaultHfcrbm();
  model.seed_clips.clear();
  EXPECT_EQ(CalibrateFootContact(model).status().code(),
            absl::StatusCode::kFailedPrecondition);
  model = DefaultHfcrbm();
  model.skeleton.bones[model.skeleton.FindBone("ltoes")].name = "lclaw";
  const absl::Status status = CalibrateFootContact(model).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(status.message().find("ltoes"), std::string::npos) << status;
}

TEST(FootContactTest, ValidatesOptions) {
  FootContactOptions options;
  EXPECT_TRUE(Validate(options).ok());
  options.no_contact_metres = options.full_contact_metres;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.full_contact_metres = -0.01;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.ground_quantile = 0.9;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.no_contact_metres = NAN;
  EXPECT_FALSE(Validate(options).ok());
}

}  // namespace
}  // namespace stylemotion
