#include "models/mocap/bvh.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/mocap/amc.h"
#include "models/mocap/skeleton.h"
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

bool FileExists(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f != nullptr) std::fclose(f);
  return f != nullptr;
}

// For each skeleton bone, the BVH joint whose world position is that bone's end
// point: the JOINT of its first child (children start where the parent ends),
// or the End Site of a leaf. The root maps to the ROOT joint. -1 when not
// found.
std::vector<int> BoneEndJoints(const Skeleton& skeleton, const BvhClip& clip) {
  auto joint_named = [&](const std::string& name) {
    for (size_t j = 0; j < clip.joints.size(); ++j) {
      if (!clip.joints[j].is_end_site && clip.joints[j].name == name) {
        return static_cast<int>(j);
      }
    }
    return -1;
  };
  std::vector<int> map(skeleton.num_bones(), -1);
  map[0] = joint_named(skeleton.bones[0].name);
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    int first_child = -1;
    for (int c = b + 1; c < skeleton.num_bones() && first_child < 0; ++c) {
      if (skeleton.bones[c].parent == b) first_child = c;
    }
    if (first_child >= 0) {
      map[b] = joint_named(skeleton.bones[first_child].name);
      continue;
    }
    const int joint = joint_named(skeleton.bones[b].name);
    for (size_t j = 0; j < clip.joints.size(); ++j) {
      if (clip.joints[j].is_end_site && clip.joints[j].parent == joint) {
        map[b] = static_cast<int>(j);
      }
    }
  }
  return map;
}

// Max distance over all frames between AMC FK end points and the BVH joints.
double MaxBvhAmcDistance(const Skeleton& skeleton, const PoseMatrix& poses,
                         const BvhClip& clip, double units_per_metre) {
  const std::vector<int> map = BoneEndJoints(skeleton, clip);
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    EXPECT_GE(map[b], 0) << skeleton.bones[b].name;
    if (map[b] < 0) return INFINITY;
  }
  double worst = 0.0;
  for (Eigen::Index f = 0; f < poses.rows(); ++f) {
    const std::vector<Vec3> amc =
        JointWorldPositions(skeleton, poses.row(f).data());
    const std::vector<Vec3> bvh =
        BvhJointWorldPositions(clip, static_cast<int>(f));
    if (bvh.size() != clip.joints.size()) return INFINITY;
    for (int b = 0; b < skeleton.num_bones(); ++b) {
      worst = std::max(worst, (amc[b] - bvh[map[b]] / units_per_metre).norm());
    }
  }
  return worst;
}

// The KEY round trip: AMC -> poses -> BVH file -> ParseBvh -> BVH FK equals AMC
// FK.
void ExpectBvhReproducesAmc(const std::string& amc_file,
                            double units_per_metre) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  absl::StatusOr<AmcMotion> motion = ReadAmc(DataPath(amc_file), skeleton);
  ASSERT_TRUE(motion.ok()) << motion.status();
  const PoseMatrix poses = AmcToPoses(skeleton, *motion);
  const std::string path = absl::StrCat(amc_file, ".", units_per_metre, ".bvh");
  ASSERT_TRUE(WriteBvh(path, skeleton, poses, 120.0, {units_per_metre}).ok());
  EXPECT_FALSE(FileExists(path + ".tmp"));
  absl::StatusOr<BvhClip> clip = ReadBvh(path);
  ASSERT_TRUE(clip.ok()) << clip.status();

  // 31 joints + 7 End Sites = 38 nodes, 96 channels (cgspeed's layout).
  ASSERT_EQ(clip->joints.size(), 38u);
  ASSERT_EQ(clip->frames.rows(), poses.rows());
  ASSERT_EQ(clip->frames.cols(), 96);
  EXPECT_NEAR(clip->frame_time, 1.0 / 120.0, 1e-12);
  int end_sites = 0;
  for (const BvhJoint& joint : clip->joints) {
    if (joint.is_end_site) {
      ++end_sites;
      continue;
    }
    EXPECT_GE(skeleton.FindBone(joint.name), 0) << joint.name;
    EXPECT_EQ(joint.channels.size(), joint.parent < 0 ? 6u : 3u) << joint.name;
  }
  EXPECT_EQ(end_sites, 7);

  const double worst =
      MaxBvhAmcDistance(skeleton, poses, *clip, units_per_metre);
  EXPECT_LT(worst, 1e-4) << amc_file;
  ::testing::Test::RecordProperty(absl::StrCat("max_error_m_", amc_file),
                                  std::to_string(worst));

  // The written Z X Y channels compose back to each bone's local rotation.
  double worst_rotation = 0.0;
  for (Eigen::Index f = 0; f < poses.rows(); f += 7) {
    int column = 3;
    for (const BvhJoint& joint : clip->joints) {
      if (joint.is_end_site) continue;
      const double* v = clip->frames.row(f).data() + column;
      const Mat3 zxy = AxisRotation(DofKind::kRz, v[0]) *
                       AxisRotation(DofKind::kRx, v[1]) *
                       AxisRotation(DofKind::kRy, v[2]);
      const int b = skeleton.FindBone(joint.name);
      worst_rotation = std::max(
          worst_rotation,
          (zxy - LocalRotation(skeleton, b, poses.row(f).data())).norm());
      column += 3;
    }
  }
  EXPECT_LT(worst_rotation, 1e-6);
  std::remove(path.c_str());
}

TEST(BvhRoundTrip, March105_19WrittenInMetresReproducesAmcJointPositions) {
  ExpectBvhReproducesAmc("105_19.amc", 1.0);
}

TEST(BvhRoundTrip,
     QuickWalk105_17WrittenInCentimetresReproducesAmcJointPositions) {
  ExpectBvhReproducesAmc("105_17.amc", 100.0);
}

TEST(BvhRoundTrip, GimbalLockedRotationsSurviveTheZxyDecomposition) {
  absl::StatusOr<Skeleton> skeleton = ParseAsf(kMiniAsf);
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  const int thigh = skeleton->FindBone("thigh");
  const int back = skeleton->FindBone("back");
  PoseMatrix poses = PoseMatrix::Zero(6, skeleton->pose_size());
  const double xs[] = {90.0, -90.0, 90.0 - 1e-9, -90.0 + 1e-7, 89.99, 0.0};
  for (int f = 0; f < 6; ++f) {
    // Root and thigh local rotations with the middle (X) angle at or near +-90.
    const Mat3 gimbal = AxisRotation(DofKind::kRz, 30 + f) *
                        AxisRotation(DofKind::kRx, xs[f]) *
                        AxisRotation(DofKind::kRy, 40 - f);
    poses.row(f).segment<3>(0) = Vec3(0.1 * f, 0.9, -0.2);
    poses.row(f).segment<3>(3) = RotationToExpMap(gimbal);
    // R_dof such that L = C * R_dof * C^-1 = gimbal.
    const Mat3& c = skeleton->bones[thigh].axis;
    poses.row(f).segment<3>(3 + 3 * thigh) =
        RotationToExpMap(c.transpose() * gimbal * c);
    poses.row(f).segment<3>(3 + 3 * back) =
        Vec3(0.0, 0.0, M_PI);  // angle exactly pi
  }
  absl::StatusOr<BvhClip> clip = ParseBvh(FormatBvh(*skeleton, poses, 30.0));
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_LT(MaxBvhAmcDistance(*skeleton, poses, *clip, 1.0), 1e-6);
}

TEST(BvhWrite, WritesAtomicallyAndReportsUnwritablePaths) {
  absl::StatusOr<Skeleton> skeleton = ParseAsf(kMiniAsf);
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  const PoseMatrix poses = PoseMatrix::Zero(3, skeleton->pose_size());
  ASSERT_TRUE(WriteBvh("mini.bvh", *skeleton, poses, 120.0).ok());
  EXPECT_TRUE(FileExists("mini.bvh"));
  EXPECT_FALSE(FileExists("mini.bvh.tmp"));
  const absl::Status missing_dir =
      WriteBvh("no/such/dir/x.bvh", *skeleton, poses, 120.0);
  EXPECT_FALSE(missing_dir.ok());
  EXPECT_THAT(std::string(missing_dir.message()),
              HasSubstr("no/such/dir/x.bvh.tmp"));
  EXPECT_EQ(
      WriteBvh("bad.bvh", *skeleton, PoseMatrix::Zero(1, 5), 120.0).code(),
      absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteBvh("bad.bvh", *skeleton, poses, 0.0).code(),
            absl::StatusCode::kInvalidArgument);
  std::remove("mini.bvh");
}

// Root at (1,2,3) with channels in X Y Z order; the joint lists Z before X so
// the intrinsic order is checked: Rz(90) * Rx(90) * (1,0,0) = (0,1,0), whereas
// the reverse order would give (0,0,1).
constexpr char kHandBvh[] =
    "HIERARCHY\r\n"
    "ROOT Hips\r\n"
    "{\r\n"
    "  OFFSET 1 2 3\r\n"
    "  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation "
    "Zrotation\r\n"
    "  JOINT Left Leg {\r\n"
    "    OFFSET 1 0 0\r\n"
    "    CHANNELS 2 Zrotation Xrotation\r\n"
    "    End Site\r\n"
    "    {\r\n"
    "      OFFSET 1 0 0\r\n"
    "    }\r\n"
    "  }\r\n"
    "  JOINT Spine\r\n"
    "  {\r\n"
    "    OFFSET 0 1 0\r\n"
    "    End Site\r\n"
    "    {\r\n"
    "      OFFSET 0 2 0\r\n"
    "    }\r\n"
    "  }\r\n"
    "}\r\n"
    "MOTION\r\n"
    "Frames: 2\r\n"
    "Frame Time: 0.04\r\n"
    "0 0 0 0 0 0 0 0\r\n"
    "0.5 0 0 0 0 90 90 90\r\n";

TEST(BvhParse, HandWrittenClipWithMixedChannelOrdersGivesStandardFk) {
  absl::StatusOr<BvhClip> clip = ParseBvh(kHandBvh);
  ASSERT_TRUE(clip.ok()) << clip.status();
  ASSERT_EQ(clip->joints.size(), 5u);
  EXPECT_EQ(clip->joints[1].name, "Left Leg");
  EXPECT_EQ(clip->joints[1].channels,
            (std::vector<std::string>{"Zrotation", "Xrotation"}));
  EXPECT_TRUE(clip->joints[2].is_end_site);
  EXPECT_EQ(clip->joints[2].parent, 1);
  EXPECT_EQ(clip->joints[3].parent, 0);
  EXPECT_DOUBLE_EQ(clip->frame_time, 0.04);
  ASSERT_EQ(clip->frames.rows(), 2);
  ASSERT_EQ(clip->frames.cols(), 8);

  const std::vector<Vec3> rest = BvhJointWorldPositions(*clip, 0);
  ASSERT_EQ(rest.size(), 5u);
  EXPECT_LT((rest[0] - Vec3(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT((rest[2] - Vec3(3, 2, 3)).norm(), 1e-12);
  EXPECT_LT((rest[4] - Vec3(1, 5, 3)).norm(), 1e-12);

  // Frame 2: root Zrotation 90 at (1.5,2,3); Left Leg Z 90 then X 90.
  const std::vector<Vec3> moved = BvhJointWorldPositions(*clip, 1);
  ASSERT_EQ(moved.size(), 5u);
  EXPECT_LT((moved[0] - Vec3(1.5, 2, 3)).norm(), 1e-12);
  EXPECT_LT((moved[1] - Vec3(1.5, 3, 3)).norm(), 1e-12);  // Rz90 * (1,0,0)
  // World = Rz90 * Rz90 * Rx90; (1,0,0) -> (1,0,0) -> (-1,0,0).
  EXPECT_LT((moved[2] - Vec3(0.5, 3, 3)).norm(), 1e-12);
  EXPECT_LT((moved[3] - Vec3(0.5, 2, 3)).norm(), 1e-12);   // Rz90 * (0,1,0)
  EXPECT_LT((moved[4] - Vec3(-1.5, 2, 3)).norm(), 1e-12);  // + Rz90 * (0,2,0)
  EXPECT_TRUE(BvhJointWorldPositions(*clip, 2).empty());
}

void ExpectBvhError(const std::string& text, absl::StatusCode code,
                    const std::string& fragment) {
  absl::StatusOr<BvhClip> clip = ParseBvh(text);
  ASSERT_FALSE(clip.ok()) << "accepted BVH expected to fail with: " << fragment;
  EXPECT_EQ(clip.status().code(), code) << clip.status();
  EXPECT_THAT(std::string(clip.status().message()), HasSubstr(fragment));
}

std::string HandWith(const std::string& from, const std::string& to) {
  const std::string text = kHandBvh;
  EXPECT_NE(text.find(from), std::string::npos) << from;
  return absl::StrReplaceAll(text, {{from, to}});
}

TEST(BvhParse, RejectsAFrameWithTheWrongChannelCount) {
  ExpectBvhError(HandWith("0 0 0 0 0 0 0 0\r\n", "0 0 0 0 0 0 0\r\n"),
                 absl::StatusCode::kInvalidArgument,
                 "BVH line 26: frame 0 has 7 values, expected 8");
  ExpectBvhError(HandWith("0 0 0 0 0 0 0 0\r\n", "0 0 0 0 0 0 0 0 0\r\n"),
                 absl::StatusCode::kInvalidArgument,
                 "has 9 values, expected 8");
}

TEST(BvhParse, RejectsNonFiniteAndUnparsableValues) {
  ExpectBvhError(HandWith("0.5 0 0 0 0 90", "0.5 0 nan 0 0 90"),
                 absl::StatusCode::kInvalidArgument,
                 "frame 1 value 3 'nan' is not a finite");
  ExpectBvhError(HandWith("0.5 0 0 0 0 90", "0.5 0 0 -inf 0 90"),
                 absl::StatusCode::kInvalidArgument, "'-inf' is not a finite");
  ExpectBvhError(
      HandWith("OFFSET 1 0 0\r\n    CHANNELS", "OFFSET 1 x 0\r\n    CHANNELS"),
      absl::StatusCode::kInvalidArgument,
      "joint 'Left Leg': OFFSET value 'x' is not a finite number");
  // Finite but beyond any capture: nested offsets like these overflowed
  // forward kinematics to infinity.
  ExpectBvhError(HandWith("OFFSET 1 0 0\r\n    CHANNELS",
                          "OFFSET 1e308 0 0\r\n    CHANNELS"),
                 absl::StatusCode::kInvalidArgument,
                 "joint 'Left Leg': OFFSET value 1e308 must be within +-1e9");
  ExpectBvhError(HandWith("0.5 0 0 0 0 90", "0.5 0 0 0 0 2e9"),
                 absl::StatusCode::kInvalidArgument,
                 "frame 1 value 6 is 2e9; must be within +-1e9");
  ExpectBvhError(HandWith("Frame Time: 0.04", "Frame Time: fast"),
                 absl::StatusCode::kInvalidArgument,
                 "Frame Time must be a positive number");
}

TEST(BvhParse, RejectsTruncatedInput) {
  const std::string text = kHandBvh;
  // Last frame line cut mid-way.
  ExpectBvhError(text.substr(0, text.size() - 8), absl::StatusCode::kDataLoss,
                 "BVH truncated at line 27");
  // Last frame line missing.
  ExpectBvhError(text.substr(0, text.find("0.5 0 0")),
                 absl::StatusCode::kDataLoss, "Frames: 2 declared, 1 present");
  // Cut inside the hierarchy.
  ExpectBvhError(text.substr(0, text.find("JOINT Spine")),
                 absl::StatusCode::kDataLoss, "truncated inside joint 'Hips'");
  ExpectBvhError(text.substr(0, text.find("MOTION")),
                 absl::StatusCode::kDataLoss, "no MOTION section");
}

TEST(BvhParse, RejectsStructuralMistakes) {
  ExpectBvhError("", absl::StatusCode::kInvalidArgument, "empty");
  ExpectBvhError(HandWith("HIERARCHY", "HIERARCHI"),
                 absl::StatusCode::kInvalidArgument, "expected HIERARCHY");
  ExpectBvhError(HandWith("Zrotation Xrotation", "Zrotation Wrotation"),
                 absl::StatusCode::kInvalidArgument,
                 "unknown channel 'Wrotation'");
  ExpectBvhError(HandWith("Zrotation Xrotation", "Zrotation Zrotation"),
                 absl::StatusCode::kInvalidArgument,
                 "channel Zrotation repeated");
  ExpectBvhError(HandWith("CHANNELS 2", "CHANNELS 7"),
                 absl::StatusCode::kInvalidArgument, "bad channel count '7'");
  ExpectBvhError(HandWith("  JOINT Spine\r\n  {", "  JOINT Spine\r\n  ("),
                 absl::StatusCode::kInvalidArgument, "expected '{', got '('");
  ExpectBvhError(HandWith("    OFFSET 0 1 0\r\n", ""),
                 absl::StatusCode::kInvalidArgument,
                 "joint 'Spine' has no OFFSET");
  ExpectBvhError(HandWith("Frames: 2", "Frames: 1"),
                 absl::StatusCode::kInvalidArgument,
                 "more frame lines than Frames: 1");
  ExpectBvhError(HandWith("Frames: 2", "Frames: -2"),
                 absl::StatusCode::kInvalidArgument, "bad frame count '-2'");
}

TEST(BvhParse, EveryPrefixOfAWrittenClipEitherParsesOrFailsWithAMessage) {
  absl::StatusOr<Skeleton> skeleton = ParseAsf(kMiniAsf);
  ASSERT_TRUE(skeleton.ok()) << skeleton.status();
  PoseMatrix poses = PoseMatrix::Random(2, skeleton->pose_size());
  const std::string text = FormatBvh(*skeleton, poses, 120.0);
  int accepted = 0;
  for (size_t n = 0; n <= text.size(); ++n) {
    absl::StatusOr<BvhClip> clip = ParseBvh(text.substr(0, n));
    if (clip.ok()) {
      ++accepted;
      EXPECT_EQ(clip->frames.rows(), 2);
      // Undetectable cuts drop digits of the very last number only.
      EXPECT_GT(n, text.rfind(' ') + 1) << n;
    } else {
      EXPECT_FALSE(clip.status().message().empty()) << n;
    }
  }
  EXPECT_GE(accepted, 2);
}

TEST(BvhRead, MissingFileIsNotFoundNamingThePath) {
  absl::StatusOr<BvhClip> clip = ReadBvh("/nonexistent/clip.bvh");
  ASSERT_FALSE(clip.ok());
  EXPECT_EQ(clip.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(clip.status().message()),
              HasSubstr("/nonexistent/clip.bvh"));
}

}  // namespace
}  // namespace stylemotion::mocap
