#include "models/mocap/amc.h"

#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/mocap/skeleton.h"
#include "models/mocap/text_util.h"
#include "tests/models/mocap/mocap_test_util.h"

namespace stylemotion::mocap {
namespace {

using testing::DataDir;
using testing::DataPath;
using ::testing::HasSubstr;
using testing::kMiniAsf;

Skeleton LoadSubject105() {
  EXPECT_FALSE(DataDir().empty()) << "STYLEMOTION_DATA_DIR is not set";
  absl::StatusOr<Skeleton> skeleton = ReadAsf(DataPath("105.asf"));
  EXPECT_TRUE(skeleton.ok()) << skeleton.status();
  return skeleton.ok() ? *std::move(skeleton) : Skeleton();
}

std::string ReadText(const std::string& path) {
  absl::StatusOr<std::string> text = internal::ReadTextFile(path);
  EXPECT_TRUE(text.ok()) << text.status();
  return text.ok() ? *std::move(text) : std::string();
}

Skeleton MiniSkeleton() {
  absl::StatusOr<Skeleton> skeleton = ParseAsf(kMiniAsf);
  EXPECT_TRUE(skeleton.ok()) << skeleton.status();
  return skeleton.ok() ? *std::move(skeleton) : Skeleton();
}

// Two frames for the mini skeleton (root 6, thigh 3, shin 1, back 3 = 13
// channels).
constexpr char kMiniAmc[] =
    "#!OML:ASF mini.asf\r\n"
    ":FULLY-SPECIFIED\r\n"
    ":DEGREES\r\n"
    "1\r\n"
    "root 1 15 2 10 20 30\r\n"
    "thigh 5 6 7\r\n"
    "shin 40\r\n"
    "back -1 -2 -3\r\n"
    "2\r\n"
    "back 1 2 3\r\n"
    "root 1.5 15 2 10 20 30\r\n"
    "shin 41\r\n"
    "thigh 5e0 6.0 +7\r\n";

std::string MiniAmcWith(const std::string& from, const std::string& to) {
  const std::string text = kMiniAmc;
  EXPECT_NE(text.find(from), std::string::npos) << from;
  return absl::StrReplaceAll(text, {{from, to}});
}

void ExpectAmcError(const std::string& text, const Skeleton& skeleton,
                    absl::StatusCode code, const std::string& fragment) {
  absl::StatusOr<AmcMotion> motion = ParseAmc(text, skeleton);
  ASSERT_FALSE(motion.ok())
      << "accepted AMC expected to fail with: " << fragment;
  EXPECT_EQ(motion.status().code(), code) << motion.status();
  EXPECT_THAT(std::string(motion.status().message()), HasSubstr(fragment));
}

struct Clip {
  const char* file;
  int frames;
};

// Frame counts from the SOURCE.md table of the data folder.
constexpr Clip kClips[] = {
    {"105_10.amc", 3175}, {"105_11.amc", 1863}, {"105_12.amc", 2222},
    {"105_13.amc", 2960}, {"105_14.amc", 2769}, {"105_15.amc", 3090},
    {"105_17.amc", 1520}, {"105_18.amc", 3363}, {"105_19.amc", 1885},
    {"105_20.amc", 2774}, {"105_22.amc", 2106}, {"105_23.amc", 2668},
    {"105_28.amc", 3307}, {"105_29.amc", 2181}, {"105_30.amc", 3139},
    {"105_32.amc", 3724}, {"105_33.amc", 2698}, {"105_35.amc", 3052},
};

TEST(AmcParse, EveryOneOfThe18ClipsHasTheFrameCountListedInSourceMd) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  double slowest_ms = 0.0;
  for (const Clip& clip : kClips) {
    const std::string text = ReadText(DataPath(clip.file));
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<AmcMotion> motion = ParseAmc(text, skeleton);
    const double ms = std::chrono::duration<double, std::milli>(
                          std::chrono::steady_clock::now() - start)
                          .count();
    slowest_ms = std::max(slowest_ms, ms);
    ASSERT_TRUE(motion.ok()) << clip.file << ": " << motion.status();
    EXPECT_EQ(motion->values.rows(), clip.frames) << clip.file;
    EXPECT_EQ(motion->values.cols(), 62) << clip.file;
    EXPECT_TRUE(motion->values.allFinite()) << clip.file;
  }
  RecordProperty("slowest_parse_ms", std::to_string(slowest_ms));
}

TEST(AmcParse, March105_19FirstFrameValuesLandInSkeletonChannelOrder) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  absl::StatusOr<AmcMotion> motion = ReadAmc(DataPath("105_19.amc"), skeleton);
  ASSERT_TRUE(motion.ok()) << motion.status();
  const auto row = motion->values.row(0);
  // root 8.75477 15.061 41.9852 177.254 -15.7752 -177.959
  EXPECT_DOUBLE_EQ(row(0), 8.75477);
  EXPECT_DOUBLE_EQ(row(5), -177.959);
  // Next in skeleton order is lhipjoint (no dofs) then lfemur -9.90526 -27.4235
  // -22.4729.
  EXPECT_DOUBLE_EQ(row(6), -9.90526);
  EXPECT_DOUBLE_EQ(row(8), -22.4729);
  EXPECT_DOUBLE_EQ(row(9), 33.5802);  // ltibia
  // Last in skeleton order is rthumb -139.165 -87.7789.
  EXPECT_DOUBLE_EQ(row(60), -139.165);
  EXPECT_DOUBLE_EQ(row(61), -87.7789);
}

TEST(AmcParse, MiniClipWithCrlfAndAnyBoneOrderParses) {
  const Skeleton skeleton = MiniSkeleton();
  absl::StatusOr<AmcMotion> motion = ParseAmc(kMiniAmc, skeleton);
  ASSERT_TRUE(motion.ok()) << motion.status();
  ASSERT_EQ(motion->values.rows(), 2);
  ASSERT_EQ(motion->values.cols(), 13);
  EXPECT_DOUBLE_EQ(motion->values(1, 0), 1.5);
  EXPECT_DOUBLE_EQ(motion->values(1, 8), 7.0);   // thigh rz
  EXPECT_DOUBLE_EQ(motion->values(1, 9), 41.0);  // shin
  EXPECT_DOUBLE_EQ(motion->values(1, 12), 3.0);  // back rz
}

TEST(AmcParse, RejectsATruncatedLastFrameAsDataLossNamingTheFrame) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  const std::string text = ReadText(DataPath("105_19.amc"));
  // Cut in the middle of frame 100, just before its rfemur line.
  const size_t frame = text.find("\n100\r\n");
  ASSERT_NE(frame, std::string::npos);
  const size_t cut = text.find("rfemur", frame);
  ExpectAmcError(text.substr(0, cut), skeleton, absl::StatusCode::kDataLoss,
                 "truncated: last frame 100");
  ExpectAmcError(
      text.substr(0, cut), skeleton, absl::StatusCode::kDataLoss,
      "is missing 8 bones: 'lfemur', 'ltibia', 'lfoot', 'ltoes', 'rfemur'");
  // Cut mid-line: the short line is a wrong value count.
  ExpectAmcError(text.substr(0, cut + 12), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "frame 100): bone 'rfemur' has 1 values, expected 3");
  // A frame number with nothing after it.
  ExpectAmcError(text.substr(0, frame + 6), skeleton,
                 absl::StatusCode::kDataLoss, "last frame 100");
}

TEST(AmcParse, RejectsAnUnknownBoneNamingLineFrameAndBone) {
  ExpectAmcError(MiniAmcWith("shin 41", "shinbone 41"), MiniSkeleton(),
                 absl::StatusCode::kInvalidArgument,
                 "AMC line 12 (frame 2): unknown bone 'shinbone'");
}

TEST(AmcParse, RejectsAWrongValueCount) {
  ExpectAmcError(MiniAmcWith("thigh 5 6 7", "thigh 5 6"), MiniSkeleton(),
                 absl::StatusCode::kInvalidArgument,
                 "bone 'thigh' has 2 values, expected 3");
  ExpectAmcError(MiniAmcWith("shin 40", "shin 40 1"), MiniSkeleton(),
                 absl::StatusCode::kInvalidArgument,
                 "bone 'shin' has 2 values, expected 1");
}

TEST(AmcParse, RejectsNanInfAndUnparsableValues) {
  const Skeleton skeleton = MiniSkeleton();
  ExpectAmcError(MiniAmcWith("back -1 -2 -3", "back -1 nan -3"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "frame 1): bone 'back' value 2 'nan' is not a finite number");
  ExpectAmcError(MiniAmcWith("back -1 -2 -3", "back -1 -2 inf"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "'inf' is not a finite number");
  ExpectAmcError(MiniAmcWith("back -1 -2 -3", "back -1 -2 1e999"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "'1e999' is not a finite number");
  ExpectAmcError(MiniAmcWith("shin 40", "shin 4.0.1"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "'4.0.1' is not a finite number");
  // Finite, but no capture means it (and sums over frames would lose it).
  ExpectAmcError(MiniAmcWith("back -1 -2 -3", "back -1 -2 1e300"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "bone 'back' value 3 is 1e+300; must be within +-1e6");
}

TEST(AmcParse, RejectsEmptyAndHeaderOnlyInput) {
  const Skeleton skeleton = MiniSkeleton();
  ExpectAmcError("", skeleton, absl::StatusCode::kInvalidArgument, "no frames");
  ExpectAmcError(":FULLY-SPECIFIED\r\n:DEGREES\r\n", skeleton,
                 absl::StatusCode::kInvalidArgument, "no frames");
}

TEST(AmcParse, RejectsFramesOutOfOrderAndIncompleteMiddleFrames) {
  const Skeleton skeleton = MiniSkeleton();
  ExpectAmcError(MiniAmcWith("\r\n2\r\n", "\r\n3\r\n"), skeleton,
                 absl::StatusCode::kInvalidArgument, "frame 3 follows frame 1");
  ExpectAmcError(MiniAmcWith("shin 40\r\n", ""), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "AMC frame 1 (line 4) is missing bone 'shin'");
  ExpectAmcError(MiniAmcWith("shin 41\r\n", "shin 41\r\nshin 41\r\n"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "bone 'shin' appears twice");
}

TEST(AmcParse, RejectsBoneLinesBeforeTheFirstFrameAndUnknownHeaders) {
  const Skeleton skeleton = MiniSkeleton();
  ExpectAmcError(MiniAmcWith("\r\n1\r\n", "\r\n"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "'root' before the first frame number");
  ExpectAmcError(MiniAmcWith(":DEGREES", ":RADIANS"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 ":RADIANS is not supported");
  ExpectAmcError(MiniAmcWith(":DEGREES", ":SOMETHING"), skeleton,
                 absl::StatusCode::kInvalidArgument,
                 "unknown header ':SOMETHING'");
}

TEST(AmcParse, EveryPrefixOfARealClipEitherParsesOrFailsWithAMessage) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  const std::string text = ReadText(DataPath("105_19.amc"));
  const std::string head = text.substr(0, text.find("\n4\r\n"));  // frames 1-3
  int accepted = 0;
  for (size_t n = 0; n <= head.size(); ++n) {
    const std::string prefix = head.substr(0, n);
    absl::StatusOr<AmcMotion> motion = ParseAmc(prefix, skeleton);
    if (!motion.ok()) {
      EXPECT_FALSE(motion.status().message().empty()) << n;
      continue;
    }
    ++accepted;
    // A cut can only go unnoticed inside a frame's last line ("ltoes" in this
    // file), e.g. dropping digits of its final number.
    const size_t end = prefix.find_last_not_of("\r\n");
    const size_t start = prefix.rfind('\n', end);
    EXPECT_EQ(prefix.compare(start + 1, 6, "ltoes "), 0) << n;
  }
  EXPECT_GE(accepted, 3);
}

TEST(AmcRead, MissingFileIsNotFoundNamingThePath) {
  absl::StatusOr<AmcMotion> motion =
      ReadAmc("/nonexistent/a.amc", MiniSkeleton());
  ASSERT_FALSE(motion.ok());
  EXPECT_EQ(motion.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(motion.status().message()),
              HasSubstr("/nonexistent/a.amc"));
}

// R_dof straight from the AMC values: first listed dof applied first.
Mat3 DofRotation(const Bone& bone, const double* values) {
  Mat3 r = Mat3::Identity();
  for (size_t d = 0; d < bone.dofs.size(); ++d) {
    r = AxisRotation(bone.dofs[d], values[d]) * r;
  }
  return r;
}

TEST(AmcToPoses, PoseRowsMatchLocalRotationsBuiltFromTheAmcValues) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  absl::StatusOr<AmcMotion> motion = ReadAmc(DataPath("105_19.amc"), skeleton);
  ASSERT_TRUE(motion.ok()) << motion.status();
  const PoseMatrix poses = AmcToPoses(skeleton, *motion);
  ASSERT_EQ(poses.rows(), 1885);
  ASSERT_EQ(poses.cols(), 96);
  double worst = 0.0;
  double max_angle = 0.0;
  for (Eigen::Index f = 0; f < poses.rows(); ++f) {
    const double* values = motion->values.row(f).data();
    const double* row = poses.row(f).data();
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(row[i], values[i] * skeleton.length_to_metres, 1e-12);
    }
    int column = 0;
    for (int b = 0; b < skeleton.num_bones(); ++b) {
      const Bone& bone = skeleton.bones[b];
      // The root's rotation channels follow its 3 translations.
      const Mat3 r_dof =
          b == 0 ? DofRotation(Bone{"",
                                    -1,
                                    Vec3::Zero(),
                                    Mat3::Identity(),
                                    {bone.dofs.begin() + 3, bone.dofs.end()},
                                    {}},
                               values + 3)
                 : DofRotation(bone, values + column);
      column += static_cast<int>(bone.dofs.size());
      const Mat3 expected = bone.axis * r_dof * bone.axis.transpose();
      worst =
          std::max(worst, (LocalRotation(skeleton, b, row) - expected).norm());
      max_angle =
          std::max(max_angle,
                   Vec3(row[3 + 3 * b], row[4 + 3 * b], row[5 + 3 * b]).norm());
      if (b > 0) {
        EXPECT_LT((ExpMapToRotation(
                       Vec3(row[3 + 3 * b], row[4 + 3 * b], row[5 + 3 * b])) -
                   r_dof)
                      .norm(),
                  1e-12);
      }
    }
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_LE(max_angle, M_PI + 1e-12);
  // Dof-less bones keep a zero exp-map.
  EXPECT_TRUE(poses.col(3 + 3 * skeleton.FindBone("lhipjoint")).isZero());
}

}  // namespace
}  // namespace stylemotion::mocap
