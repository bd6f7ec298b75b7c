// Foot-contact cleanup: planted feet stay put, feet in the air leave the
// generated root motion alone, the root stage changes only the root's ground
// position and the leg stage only the legs, and on the default model they
// remove most of the skating of generated walks.
#include "models/motion/foot_contact.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <vector>

#include "gtest/gtest.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/motion/preprocessing.h"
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
    const mocap::Skeleton& skeleton, const FootContactCalibration& calibration,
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
               const FootContactCalibration& calibration, const MatrixD& poses,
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

// A real pose: frame `frame` of a seed clip (decoded as the cleanup sees it).
MatrixD SeedPose(const StyleModel& model, const char* clip_name, int frame) {
  const SeedClip* clip = model.FindSeedClip(clip_name);
  EXPECT_NE(clip, nullptr);
  const MatrixD poses =
      BodyCentredToPoses(DenormalizeFeatures(model.features, clip->frames));
  return poses.middleRows(frame, 1);
}

// A real standing-height pose with the left foot planted: the first frame of
// the march seed clip.
MatrixD FirstSeedPose(const StyleModel& model) {
  return SeedPose(model, "march", 0);
}

// The root stage alone: no heading hold, no pace floor, no smoothing.
FootContactOptions RootStageOnly() {
  FootContactOptions options;
  options.hold_heading = false;
  options.keep_model_speed = false;
  options.smooth_pose = false;
  return options;
}

// The server's stages but the smoothing, which changes every channel.
FootContactOptions Unsmoothed() {
  FootContactOptions options;
  options.smooth_pose = false;
  return options;
}

// The root stage with the opt-in leg stage.
FootContactOptions Holding() {
  FootContactOptions options = RootStageOnly();
  options.hold_planted_feet = true;
  return options;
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
  const MatrixD cleaned =
      CleanFootContact(model.skeleton, *calibration, poses, Unsmoothed());
  EXPECT_LT((cleaned - poses).cwiseAbs().maxCoeff(), 1e-12);
}

// Horizontal movement (m) of every foot point from frame t - 1 to t that is
// within `height` of its ground height at both.
double PlantedPointMotion(const StyleModel& model,
                          const FootContactCalibration& calibration,
                          const MatrixD& poses, int t, double height = 0.03) {
  const auto p =
      FootPointsOf(model.skeleton, calibration, poses.row(t - 1).data());
  const auto q = FootPointsOf(model.skeleton, calibration, poses.row(t).data());
  double most = 0;
  for (int i = 0; i < kFootPoints; ++i) {
    const double limit = calibration.ground_heights[i] + height;
    if (p[i].y() < limit && q[i].y() < limit) {
      most =
          std::max(most, std::hypot(q[i].x() - p[i].x(), q[i].z() - p[i].z()));
    }
  }
  return most;
}

// Both feet planted (standing still long enough to lock), then the left thigh
// swings forward a little each frame:
// no root motion keeps both feet still, so the root stage alone leaves a foot
// sliding; the leg stage holds every planted point where it touched down. Once
// the body is lifted clear, the hold is let go of within release_seconds.
TEST(FootContactTest, HoldsPlantedFeetTheLegsDisagreeAboutAndLetsGoInTheAir) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok());
  const int thigh = model.skeleton.FindBone("lfemur");
  // Sadwalk frame 5: all six foot points within 3 cm of the ground.
  const MatrixD pose = SeedPose(model, "sadwalk", 5);
  // Still for kStill frames (longer than the lock delay), swinging until kDrag.
  constexpr int kStill = 4, kDrag = 12, kAir = 8;
  ASSERT_GT(kStill, std::lround(FootContactOptions{}.lock_delay_seconds *
                                calibration->fps));
  MatrixD poses = pose.replicate(kDrag + kAir, 1);
  for (int t = 0; t < poses.rows(); ++t) {
    // A small extra thigh rotation about the thigh's own x axis (swing).
    const int step = std::clamp(t - kStill, 0, kDrag - 1 - kStill);
    const Mat3 swing = mocap::AxisRotation(mocap::DofKind::kRx, -0.4 * step);
    const Vec3 r(pose(0, 3 + 3 * thigh), pose(0, 4 + 3 * thigh),
                 pose(0, 5 + 3 * thigh));
    const Vec3 swung =
        mocap::RotationToExpMap(swing * mocap::ExpMapToRotation(r));
    for (int k = 0; k < 3; ++k) poses(t, 3 + 3 * thigh + k) = swung[k];
    if (t >= kDrag) poses(t, 1) += 0.5;  // lifted clear of the ground
  }
  const MatrixD rooted =
      CleanFootContact(model.skeleton, *calibration, poses, Unsmoothed());
  const MatrixD held =
      CleanFootContact(model.skeleton, *calibration, poses, Holding());
  double rooted_slide = 0, held_slide = 0;
  for (int t = kStill + 1; t < kDrag; ++t) {
    rooted_slide = std::max(rooted_slide,
                            PlantedPointMotion(model, *calibration, rooted, t));
    held_slide =
        std::max(held_slide, PlantedPointMotion(model, *calibration, held, t));
  }
  std::printf(
      "largest planted-point step: root moved %.4f m, feet held %.4f m\n",
      rooted_slide, held_slide);
  EXPECT_GT(rooted_slide, 0.002);  // a few mm a frame
  EXPECT_LT(held_slide, 0.1 * rooted_slide);
  // In the air the legs return to the generated pose.
  const int released =
      kDrag + static_cast<int>(std::lround(
                  FootContactOptions{}.release_seconds * calibration->fps));
  EXPECT_EQ(calibration->fps, model.fps);
  for (int t = released; t < poses.rows(); ++t) {
    for (int c = 3; c < poses.cols(); ++c) {
      EXPECT_NEAR(held(t, c), poses(t, c), 1e-12) << t << " " << c;
    }
  }
  EXPECT_GT((held.row(kDrag - 1) - poses.row(kDrag - 1)).cwiseAbs().maxCoeff(),
            1e-3);
}

// A non-finite frame passes through and the stream starts afresh after it:
// the frames after it are cleaned exactly as a new stream would clean them.
TEST(FootContactTest, ANonFiniteFrameDoesNotPoisonTheFramesAfterIt) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok());
  const SeedClip* clip = model.FindSeedClip("sadwalk");
  ASSERT_NE(clip, nullptr);
  const MatrixD poses =
      BodyCentredToPoses(DenormalizeFeatures(model.features, clip->frames))
          .topRows(60);
  MatrixD broken = poses;
  broken(30, 3 + 3 * model.skeleton.FindBone("lfemur")) = NAN;
  for (bool hold : {false, true}) {
    FootContactOptions options;
    options.hold_planted_feet = hold;
    const MatrixD cleaned =
        CleanFootContact(model.skeleton, *calibration, broken, options);
    EXPECT_TRUE(
        std::isnan(cleaned(30, 3 + 3 * model.skeleton.FindBone("lfemur"))));
    const MatrixD fresh = CleanFootContact(
        model.skeleton, *calibration, MatrixD(poses.bottomRows(29)), options);
    EXPECT_TRUE(cleaned.bottomRows(29).allFinite()) << hold;
    EXPECT_EQ(MatrixD(cleaned.bottomRows(29)), fresh) << hold;
  }
}

// 150 frames of a 50/50 multi-path blend of the default HFCRBM, raw.
MatrixD GeneratedBlend(const char* a, const char* b) {
  const StyleModel& model = DefaultHfcrbm();
  GeneratorOptions options;
  options.mode = InterpolationMode::kMultiPath;
  options.style.assign(model.num_styles(), 0.0f);
  options.style[model.FindStyle(a)] = 0.5f;
  options.style[model.FindStyle(b)] = 0.5f;
  options.seed_clip = a;
  options.gibbs_iterations = 30;
  auto generator = Generator::Create(SharedDefaultHfcrbm(), options);
  EXPECT_TRUE(generator.ok()) << generator.status();
  MatrixD poses(150, model.skeleton.pose_size());
  GeneratedFrame frame;
  for (int t = 0; t < poses.rows(); ++t) {
    (*generator)->Step(&frame);
    for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frame.pose[c];
  }
  return poses;
}

// On generated blends: moving the root alone (no heading hold, no pace floor)
// removes most of the skating and changes only the root's ground position;
// holding planted feet with leg IK removes more and also changes only the
// thighs and shins.
TEST(FootContactTest, RemovesMostSkatingOfGeneratedWalks) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok());
  std::set<int> leg_columns = {0, 2};
  for (const char* name : {"lfemur", "ltibia", "rfemur", "rtibia"}) {
    const int bone = model.skeleton.FindBone(name);
    for (int k = 0; k < 3; ++k) leg_columns.insert(3 + 3 * bone + k);
  }
  for (const auto& [a, b] :
       {std::pair<const char*, const char*>{"march", "quickwalk"},
        {"sadwalk", "sexywalk"}}) {
    const MatrixD poses = GeneratedBlend(a, b);
    const MatrixD rooted =
        CleanFootContact(model.skeleton, *calibration, poses, RootStageOnly());
    const MatrixD held =
        CleanFootContact(model.skeleton, *calibration, poses, Holding());
    const double raw = Skating(model, *calibration, poses);
    const double root_skating = Skating(model, *calibration, rooted);
    const double held_skating = Skating(model, *calibration, held);
    std::printf(
        "%s x %s: skating raw %.3f m/s, root moved %.3f m/s, feet held %.3f "
        "m/s\n",
        a, b, raw, root_skating, held_skating);
    EXPECT_LT(root_skating, 0.5 * raw) << a << " x " << b;
    EXPECT_LT(held_skating, root_skating) << a << " x " << b;
    for (int c = 0; c < poses.cols(); ++c) {
      if (c != 0 && c != 2) {
        EXPECT_EQ(rooted.col(c), poses.col(c)) << "column " << c;
      }
      if (leg_columns.count(c) == 0) {
        EXPECT_EQ(held.col(c), poses.col(c)) << "column " << c;
      }
    }
    EXPECT_TRUE(held.allFinite());
  }
}

// The generator's options are the same cleanup applied to its raw output, so
// the evaluation's served rows (CleanFootContact of the raw clip) are what the
// server streams, with and without the leg stage.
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
  options.hold_planted_feet = true;
  auto held = Generator::Create(SharedDefaultHfcrbm(), options);
  ASSERT_TRUE(raw.ok() && clean.ok() && held.ok());
  MatrixD raw_poses(60, model.skeleton.pose_size());
  MatrixD clean_poses(60, model.skeleton.pose_size());
  MatrixD held_poses(60, model.skeleton.pose_size());
  GeneratedFrame frame;
  for (int t = 0; t < 60; ++t) {
    (*raw)->Step(&frame);
    for (int c = 0; c < raw_poses.cols(); ++c) raw_poses(t, c) = frame.pose[c];
    (*clean)->Step(&frame);
    for (int c = 0; c < clean_poses.cols(); ++c)
      clean_poses(t, c) = frame.pose[c];
    (*held)->Step(&frame);
    for (int c = 0; c < held_poses.cols(); ++c)
      held_poses(t, c) = frame.pose[c];
  }
  EXPECT_EQ(clean_poses,
            CleanFootContact(model.skeleton, *model.foot_contact, raw_poses));
  FootContactOptions served_holding;  // the server's defaults, plus the hold
  served_holding.hold_planted_feet = true;
  EXPECT_EQ(held_poses, CleanFootContact(model.skeleton, *model.foot_contact,
                                         raw_poses, served_holding));
  EXPECT_NE(clean_poses, raw_poses);
  EXPECT_NE(held_poses, clean_poses);
}

TEST(FootContactTest, GeneratorRefusesToHoldFeetWithoutTheCleanup) {
  GeneratorOptions options;
  options.style.assign(DefaultHfcrbm().num_styles(), 0.0f);
  options.style[0] = 1;
  options.hold_planted_feet = true;
  auto generator = Generator::Create(SharedDefaultHfcrbm(), options);
  ASSERT_FALSE(generator.ok());
  EXPECT_EQ(generator.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(generator.status().message().find("needs foot_contact_cleanup"),
            std::string::npos)
      << generator.status();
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
  options = {};
  options.lock_weight = 0;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.max_lock_slip_metres = INFINITY;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.release_seconds = -1;
  EXPECT_FALSE(Validate(options).ok());
  options.release_seconds = NAN;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.lock_delay_seconds = -0.1;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.heading_average_seconds = 0;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.speed_average_seconds = NAN;
  EXPECT_FALSE(Validate(options).ok());
  options = {};
  options.min_speed_fraction = 1.5;
  EXPECT_FALSE(Validate(options).ok());
}

// Ground distance (m) the root covers from frame `from` to the last.
double NetTravel(const MatrixD& poses, int from) {
  const int last = static_cast<int>(poses.rows()) - 1;
  return std::hypot(poses(last, 0) - poses(from, 0),
                    poses(last, 2) - poses(from, 2));
}

// Where both feet are down and the legs move them against each other (march x
// quickwalk), the root stage alone all but stops the walk; the served default
// keeps at least min_speed_fraction of the model's pace.
TEST(FootContactTest, TheServedRootKeepsTheModelsPace) {
  const StyleModel& model = DefaultHfcrbm();
  auto calibration = CalibrateFootContact(model);
  ASSERT_TRUE(calibration.ok());
  const MatrixD raw = GeneratedBlend("march", "quickwalk");
  const MatrixD alone =
      CleanFootContact(model.skeleton, *calibration, raw, RootStageOnly());
  const MatrixD served = CleanFootContact(model.skeleton, *calibration, raw);
  // After the first second, over which the pace is averaged.
  const int from = static_cast<int>(std::lround(calibration->fps));
  std::printf(
      "march x quickwalk: net travel raw %.2f m, root stage %.2f m, "
      "served %.2f m\n",
      NetTravel(raw, from), NetTravel(alone, from), NetTravel(served, from));
  EXPECT_LT(NetTravel(alone, from), 0.6 * NetTravel(raw, from));
  EXPECT_GT(
      NetTravel(served, from),
      0.85 * FootContactOptions{}.min_speed_fraction * NetTravel(raw, from));
}

// The heading hold turns the whole body about the vertical: the heading
// averaged over a second stays put, the root's height, tilt and every joint
// stay as generated.
TEST(FootContactTest, HeadingHoldRemovesUnaskedTurning) {
  const StyleModel& model = DefaultHfcrbm();
  // A pose walking forward 1.2 m/s while turning 10 degrees a second.
  const MatrixD pose = FirstSeedPose(model);
  const double fps = 30, turn = 10 * M_PI / 180 / fps;
  MatrixD poses = pose.replicate(300, 1);
  const Mat3 root =
      mocap::ExpMapToRotation(Vec3(pose(0, 3), pose(0, 4), pose(0, 5)));
  Vec3 position(pose(0, 0), pose(0, 1), pose(0, 2));
  for (int t = 0; t < poses.rows(); ++t) {
    const Mat3 r = HeadingRotation(turn * t) * root;
    const Vec3 e = mocap::RotationToExpMap(r);
    const Vec3 forward = r.col(0).cross(Vec3::UnitY()).normalized();
    position += 1.2 / fps * forward;
    for (int k = 0; k < 3; ++k) poses(t, 3 + k) = e[k];
    poses(t, 0) = position.x();
    poses(t, 2) = position.z();
    EXPECT_NEAR(RootHeading(r) - RootHeading(root),
                std::remainder(turn * t, 2 * M_PI), 1e-9);
  }
  HeadingHold hold(fps);
  MatrixD held = poses;
  std::vector<double> corrections;
  for (int t = 0; t < held.rows(); ++t) {
    hold.Apply(held.row(t).data());
    corrections.push_back(hold.correction());
  }
  auto heading = [](const MatrixD& p, int t) {
    return RootHeading(
        mocap::ExpMapToRotation(Vec3(p(t, 3), p(t, 4), p(t, 5))));
  };
  // After the first second the heading no longer moves.
  for (int t = 31; t < held.rows(); ++t) {
    EXPECT_NEAR(std::remainder(heading(held, t) - heading(held, 30), 2 * M_PI),
                0, 1e-6)
        << t;
  }
  for (int t = 0; t < held.rows(); ++t) {
    EXPECT_EQ(held(t, 1), poses(t, 1));
    for (int c = 6; c < held.cols(); ++c) EXPECT_EQ(held(t, c), poses(t, c));
    // Only a turn about the vertical: the root's up axis is unchanged.
    const Mat3 a =
        mocap::ExpMapToRotation(Vec3(held(t, 3), held(t, 4), held(t, 5)));
    const Mat3 b =
        mocap::ExpMapToRotation(Vec3(poses(t, 3), poses(t, 4), poses(t, 5)));
    EXPECT_LT((a - HeadingRotation(corrections[t]) * b).norm(), 1e-9) << t;
  }
  // A restart (after a frame the cleanup could not use) keeps the correction:
  // the heading does not snap back to the model's.
  HeadingHold restarted(fps);
  MatrixD again = poses;
  for (int t = 0; t < again.rows(); ++t) {
    if (t == 200) restarted.Restart();
    restarted.Apply(again.row(t).data());
  }
  for (int t = 200; t < 230; ++t) {
    EXPECT_LT(std::abs(std::remainder(heading(again, t) - heading(again, 199),
                                      2 * M_PI)),
              (t - 199) * turn + 1e-9)
        << t;
  }
  // The walk goes straight: its last 5 s travel 6 m along one line.
  const Vec3 d1(held(150, 0) - held(30, 0), 0, held(150, 2) - held(30, 2));
  const Vec3 d2(held(299, 0) - held(150, 0), 0, held(299, 2) - held(150, 2));
  EXPECT_GT(d1.normalized().dot(d2.normalized()), std::cos(M_PI / 180));
}

}  // namespace
}  // namespace stylemotion
