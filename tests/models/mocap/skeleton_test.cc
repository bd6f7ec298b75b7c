#include "models/mocap/skeleton.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_replace.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/mocap/amc.h"
#include "models/mocap/text_util.h"
#include "tests/models/mocap/mocap_test_util.h"

namespace stylemotion::mocap {
namespace {

using testing::DataDir;
using testing::DataPath;
using ::testing::HasSubstr;
using testing::kMiniAsf;

constexpr double kPi = M_PI;

Skeleton LoadSubject105() {
  EXPECT_FALSE(DataDir().empty()) << "STYLEMOTION_DATA_DIR is not set";
  absl::StatusOr<Skeleton> skeleton = ReadAsf(DataPath("105.asf"));
  EXPECT_TRUE(skeleton.ok()) << skeleton.status();
  return skeleton.ok() ? *std::move(skeleton) : Skeleton();
}

// --- ASF parsing
// -----------------------------------------------------------------

TEST(AsfParse, Subject105HasThirtyOneBonesInHierarchyDfsOrder) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  const std::vector<std::string> expected = {
      "root",      "lhipjoint", "lfemur",    "ltibia",   "lfoot",
      "ltoes",     "rhipjoint", "rfemur",    "rtibia",   "rfoot",
      "rtoes",     "lowerback", "upperback", "thorax",   "lowerneck",
      "upperneck", "head",      "lclavicle", "lhumerus", "lradius",
      "lwrist",    "lhand",     "lfingers",  "lthumb",   "rclavicle",
      "rhumerus",  "rradius",   "rwrist",    "rhand",    "rfingers",
      "rthumb"};
  for (int b = 0; b < 31; ++b) {
    EXPECT_EQ(skeleton.bones[b].name, expected[b]) << b;
  }
  EXPECT_EQ(skeleton.name, "VICON");
  EXPECT_EQ(skeleton.bones[0].parent, -1);
  for (int b = 1; b < 31; ++b) {
    EXPECT_GE(skeleton.bones[b].parent, 0) << skeleton.bones[b].name;
    EXPECT_LT(skeleton.bones[b].parent, b) << skeleton.bones[b].name;
  }
  auto parent_of = [&](const char* name) {
    return skeleton.bones[skeleton.bones[skeleton.FindBone(name)].parent].name;
  };
  EXPECT_EQ(parent_of("lhipjoint"), "root");
  EXPECT_EQ(parent_of("lowerback"), "root");
  EXPECT_EQ(parent_of("rclavicle"), "thorax");
  EXPECT_EQ(parent_of("lthumb"), "lwrist");
  EXPECT_EQ(skeleton.FindBone("nosuchbone"), -1);
  EXPECT_EQ(skeleton.pose_size(), 96);
}

TEST(AsfParse, Subject105DofsSumTo62WithRootSixAndHipJointsNone) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  int total = 0;
  for (const Bone& bone : skeleton.bones) {
    total += static_cast<int>(bone.dofs.size());
  }
  EXPECT_EQ(total, 62);
  EXPECT_EQ(skeleton.bones[0].dofs,
            (std::vector<DofKind>{DofKind::kTx, DofKind::kTy, DofKind::kTz,
                                  DofKind::kRx, DofKind::kRy, DofKind::kRz}));
  EXPECT_TRUE(skeleton.bones[skeleton.FindBone("lhipjoint")].dofs.empty());
  EXPECT_TRUE(skeleton.bones[skeleton.FindBone("rhipjoint")].dofs.empty());
  EXPECT_EQ(skeleton.bones[skeleton.FindBone("lfoot")].dofs,
            (std::vector<DofKind>{DofKind::kRx, DofKind::kRz}));
  EXPECT_EQ(skeleton.bones[skeleton.FindBone("rwrist")].dofs,
            (std::vector<DofKind>{DofKind::kRy}));
}

TEST(AsfParse, Subject105LimitsAreDegreesOnePerDofAcrossContinuationLines) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  const Bone& lfemur = skeleton.bones[skeleton.FindBone("lfemur")];
  ASSERT_EQ(lfemur.limits.size(), 3u);
  EXPECT_DOUBLE_EQ(lfemur.limits[0][0], -160.0);
  EXPECT_DOUBLE_EQ(lfemur.limits[0][1], 20.0);
  EXPECT_DOUBLE_EQ(lfemur.limits[1][0], -70.0);
  EXPECT_DOUBLE_EQ(lfemur.limits[2][1], 70.0);
  for (int b = 1; b < skeleton.num_bones(); ++b) {
    EXPECT_EQ(skeleton.bones[b].limits.size(), skeleton.bones[b].dofs.size())
        << skeleton.bones[b].name;
  }
}

TEST(AsfParse, Subject105BoneVectorsAreMetresAndAxisIsZyxOfDegrees) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  EXPECT_DOUBLE_EQ(skeleton.length_to_metres, 0.0254 / 0.45);
  const Bone& lfemur = skeleton.bones[skeleton.FindBone("lfemur")];
  const Vec3 expected = Vec3(0.34202, -0.939693, 0) * 6.59069 * 0.0254 / 0.45;
  EXPECT_LT((lfemur.bone_vector - expected).norm(), 1e-12);
  EXPECT_LT((lfemur.axis - AxisRotation(DofKind::kRz, 20)).norm(), 1e-12);
  // lfoot: axis -90 ~0 20 XYZ = Rz(20) * Ry(~0) * Rx(-90).
  const Bone& lfoot = skeleton.bones[skeleton.FindBone("lfoot")];
  const Mat3 foot_axis = AxisRotation(DofKind::kRz, 20) *
                         AxisRotation(DofKind::kRy, 7.62852e-016) *
                         AxisRotation(DofKind::kRx, -90);
  EXPECT_LT((lfoot.axis - foot_axis).norm(), 1e-12);
  EXPECT_TRUE(skeleton.bones[0].bone_vector.isZero());
  EXPECT_TRUE(skeleton.root_position.isZero());
}

TEST(AsfParse, MiniSkeletonParsesTheSameWithCrlfLineEndings) {
  absl::StatusOr<Skeleton> lf = ParseAsf(kMiniAsf);
  ASSERT_TRUE(lf.ok()) << lf.status();
  const std::string crlf = absl::StrReplaceAll(kMiniAsf, {{"\n", "\r\n"}});
  absl::StatusOr<Skeleton> cr = ParseAsf(crlf);
  ASSERT_TRUE(cr.ok()) << cr.status();
  ASSERT_EQ(cr->num_bones(), 5);
  EXPECT_EQ(cr->name, "mini");
  for (int b = 0; b < 5; ++b) {
    EXPECT_EQ(cr->bones[b].name, lf->bones[b].name);
    EXPECT_EQ(cr->bones[b].parent, lf->bones[b].parent);
    EXPECT_EQ(cr->bones[b].bone_vector, lf->bones[b].bone_vector);
  }
  EXPECT_EQ(cr->bones[4].name, "back");
  ASSERT_EQ(cr->bones[4].limits.size(), 3u);
  EXPECT_DOUBLE_EQ(cr->bones[4].limits[1][1], 30.0);
}

void ExpectAsfError(const std::string& text, const std::string& fragment) {
  absl::StatusOr<Skeleton> skeleton = ParseAsf(text);
  ASSERT_FALSE(skeleton.ok())
      << "accepted ASF expected to fail with: " << fragment;
  EXPECT_EQ(skeleton.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(skeleton.status().message()), HasSubstr(fragment));
}

std::string MiniWith(const std::string& from, const std::string& to) {
  const std::string text = kMiniAsf;
  EXPECT_NE(text.find(from), std::string::npos) << from;
  return absl::StrReplaceAll(text, {{from, to}});
}

TEST(AsfParse, RejectsEmptyText) {
  ExpectAsfError("", "empty");
  ExpectAsfError("# only a comment\r\n\r\n", "empty");
}

TEST(AsfParse, RejectsHierarchyNamingAnUnknownBone) {
  const std::string text = MiniWith("thigh shin", "thigh shinn");
  ExpectAsfError(text, "unknown bone 'shinn'");
  const int line =
      1 + static_cast<int>(std::count(
              text.begin(), text.begin() + text.find("thigh shinn"), '\n'));
  ExpectAsfError(text, "ASF line " + std::to_string(line) + ":");
}

TEST(AsfParse, RejectsABadNumberNamingTheField) {
  ExpectAsfError(MiniWith("length 6.5", "length 6.5x"), "bad number '6.5x'");
  ExpectAsfError(MiniWith("direction 0 1 0", "direction 0 nan 0"), "direction");
  ExpectAsfError(MiniWith("(-10.0 170.0)", "(-10.0 abc)"),
                 "bad number 'abc' in limits");
  ExpectAsfError(MiniWith("length 0.45", "length 0"),
                 "'length' must be a number in [1e-6, 1e6]");
  // Finite but so small that its inverse, the unit scale, is not.
  ExpectAsfError(MiniWith("length 0.45", "length 1e-320"),
                 "'length' must be a number in [1e-6, 1e6]");
}

TEST(AsfParse, RejectsABoneWithNoParentPathToRoot) {
  ExpectAsfError(MiniWith("    thigh shin\n", ""),
                 "bone 'shin' has no parent path to root");
  // A cycle away from the root is unreachable too.
  const std::string cycle = absl::StrReplaceAll(
      kMiniAsf, {{"    hip thigh\n", ""},
                 {"    thigh shin\n", "    thigh shin\n    shin thigh\n"}});
  ExpectAsfError(cycle, "has no parent path to root");
  ExpectAsfError(MiniWith("    thigh shin\n", "    shin back\n"),
                 "already has parent 'root'");
}

TEST(AsfParse, RejectsStructuralMistakes) {
  ExpectAsfError(MiniWith("    dof rx\n", "    dof rx ry\n"),
                 "1 limits for 2 dofs");
  ExpectAsfError(MiniWith("    dof rx\n", "    dof rq\n"),
                 "unsupported dof 'rq'");
  ExpectAsfError(MiniWith("    dof rx\n", "    dof tx\n"), "translation dof");
  ExpectAsfError(MiniWith("name shin", "name thigh"),
                 "duplicate bone name 'thigh'");
  ExpectAsfError(MiniWith(":documentation", ":docs"),
                 "unknown section ':docs'");
  ExpectAsfError(MiniWith("angle deg", "angle rad"), "only deg");
  ExpectAsfError(MiniWith("axis 0 0 20  XYZ", "axis 0 0 20  XXZ"),
                 "permutation of XYZ");
  ExpectAsfError(MiniWith("order TX TY TZ RX RY RZ", "order TX TY TZ RX RY"),
                 "TX TY TZ RX RY RZ");
  ExpectAsfError(MiniWith("     length 3\n", ""), "bone 'back': no 'length'");
  ExpectAsfError(MiniWith("    thigh shin\n  end\n", "    thigh shin\n"),
                 ":hierarchy has no 'end'");
}

TEST(AsfParse, EveryPrefixOfTheRealFileEitherParsesOrFailsWithAMessage) {
  absl::StatusOr<std::string> text =
      internal::ReadTextFile(DataPath("105.asf"));
  ASSERT_TRUE(text.ok()) << text.status();
  int accepted = 0;
  for (size_t n = 0; n < text->size(); ++n) {
    absl::StatusOr<Skeleton> skeleton =
        ParseAsf(std::string_view(*text).substr(0, n));
    if (skeleton.ok()) {
      ++accepted;
    } else {
      EXPECT_FALSE(skeleton.status().message().empty()) << n;
    }
  }
  // Only cuts inside the final "end" line's trailing whitespace can be
  // complete.
  EXPECT_LE(accepted, 4);
}

TEST(AsfRead, MissingFileIsNotFoundNamingThePath) {
  absl::StatusOr<Skeleton> skeleton = ReadAsf("/nonexistent/dir/x.asf");
  ASSERT_FALSE(skeleton.ok());
  EXPECT_EQ(skeleton.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(skeleton.status().message()),
              HasSubstr("/nonexistent/dir/x.asf"));
}

// --- Rotation helpers
// ---------------------------------------------------------------

double RotationDistance(const Mat3& a, const Mat3& b) { return (a - b).norm(); }

TEST(Rotation, AxisRotationIsRightHandedInDegrees) {
  EXPECT_LT(
      (AxisRotation(DofKind::kRz, 90) * Vec3::UnitX() - Vec3::UnitY()).norm(),
      1e-15);
  EXPECT_LT(
      (AxisRotation(DofKind::kRx, 90) * Vec3::UnitY() - Vec3::UnitZ()).norm(),
      1e-15);
  EXPECT_LT(
      (AxisRotation(DofKind::kRy, 90) * Vec3::UnitZ() - Vec3::UnitX()).norm(),
      1e-15);
  EXPECT_TRUE(AxisRotation(DofKind::kTx, 30).isIdentity());
}

TEST(Rotation, ExpMapRoundTripsForRandomRotations) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, kPi - 1e-3);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 axis = Vec3(unit(rng), unit(rng), unit(rng)).normalized();
    const Vec3 r = axis * angle(rng);
    const Mat3 R = ExpMapToRotation(r);
    EXPECT_LT((R * R.transpose() - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    EXPECT_LT((RotationToExpMap(R) - r).norm(), 1e-12) << r.transpose();
  }
}

TEST(Rotation, ExpMapRoundTripsNearZeroAngle) {
  for (double a :
       {0.0, 1e-300, 1e-12, 1e-9, 1e-7, 1e-6, 1.0001e-6, 1e-5, 1e-3}) {
    const Vec3 r = Vec3(0.3, -0.5, 0.81).normalized() * a;
    const Mat3 R = ExpMapToRotation(r);
    EXPECT_LT((R * R.transpose() - Mat3::Identity()).norm(), 1e-15) << a;
    const Vec3 back = RotationToExpMap(R);
    EXPECT_LT((back - r).norm(), 1e-15 + 1e-9 * a) << a;
    EXPECT_TRUE(back.allFinite());
  }
}

TEST(Rotation, ExpMapNearPiKeepsTheRotationAndAngleAtMostPi) {
  const Vec3 axis = Vec3(-0.2, 0.9, 0.4).normalized();
  for (double eps : {1e-3, 1e-6, 1e-9, 1e-12, 0.0}) {
    const Vec3 r = axis * (kPi - eps);
    const Mat3 R = ExpMapToRotation(r);
    const Vec3 back = RotationToExpMap(R);
    EXPECT_LE(back.norm(), kPi + 1e-15) << eps;
    EXPECT_NEAR(back.norm(), kPi - eps, 1e-9) << eps;
    EXPECT_LT(RotationDistance(ExpMapToRotation(back), R), 1e-12) << eps;
    // Away from exactly pi the axis sign is determined.
    if (eps >= 1e-6) {
      EXPECT_LT((back - r).norm(), 1e-9) << eps;
    }
  }
}

TEST(Rotation, ExpMapAnglesAbovePiWrapIntoZeroToPi) {
  const Vec3 axis = Vec3(1, 2, 3).normalized();
  for (double a : {kPi + 1e-9, kPi + 0.5, 1.5 * kPi, 2 * kPi - 1e-6, 2 * kPi,
                   3 * kPi + 0.2}) {
    const Mat3 R = ExpMapToRotation(axis * a);
    const Vec3 back = RotationToExpMap(R);
    EXPECT_GE(back.norm(), 0.0);
    EXPECT_LE(back.norm(), kPi + 1e-15) << a;
    EXPECT_LT(RotationDistance(ExpMapToRotation(back), R), 1e-12) << a;
  }
  // quat2expmap's wrap: angle 2pi - a about the negated axis.
  const Vec3 back = RotationToExpMap(ExpMapToRotation(axis * (kPi + 0.5)));
  EXPECT_LT((back - (-axis * (kPi - 0.5))).norm(), 1e-12);
}

TEST(Rotation, RotationToExpMapToleratesSlightlyNonOrthonormalInput) {
  Mat3 R = ExpMapToRotation(Vec3(0.1, 2.0, -0.3));
  R(0, 1) += 1e-9;
  const Vec3 back = RotationToExpMap(R);
  EXPECT_TRUE(back.allFinite());
  EXPECT_LT((back - Vec3(0.1, 2.0, -0.3)).norm(), 1e-8);
}

// --- Forward kinematics
// ------------------------------------------------------------

TEST(ForwardKinematics, RestPoseEndPointsAreCumulativeBoneVectors) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  std::vector<double> pose(skeleton.pose_size(), 0.0);
  const std::vector<Vec3> ends = JointWorldPositions(skeleton, pose.data());
  ASSERT_EQ(ends.size(), 31u);
  EXPECT_TRUE(ends[0].isZero());
  for (int b = 1; b < skeleton.num_bones(); ++b) {
    Vec3 expected = Vec3::Zero();
    for (int a = b; a > 0; a = skeleton.bones[a].parent) {
      expected += skeleton.bones[a].bone_vector;
    }
    EXPECT_LT((ends[b] - expected).norm(), 1e-12) << skeleton.bones[b].name;
    EXPECT_TRUE(LocalRotation(skeleton, b, pose.data()).isIdentity(1e-15));
  }
}

TEST(ForwardKinematics, March105_19FrameOneStandsOnTheGround) {
  const Skeleton skeleton = LoadSubject105();
  ASSERT_EQ(skeleton.num_bones(), 31);
  absl::StatusOr<AmcMotion> motion = ReadAmc(DataPath("105_19.amc"), skeleton);
  ASSERT_TRUE(motion.ok()) << motion.status();
  const PoseMatrix poses = AmcToPoses(skeleton, *motion);
  const std::vector<Vec3> ends =
      JointWorldPositions(skeleton, poses.row(0).data());
  // AMC root line: 8.75477 15.061 41.9852 (ASF units).
  EXPECT_NEAR(ends[0].y(), 15.061 * 0.0254 / 0.45, 1e-12);
  EXPECT_NEAR(ends[0].y(), 0.85, 0.03);
  double lowest = ends[0].y();
  for (const Vec3& p : ends) lowest = std::min(lowest, p.y());
  EXPECT_LT(lowest, 0.15);
  EXPECT_GT(lowest, -0.05);
  const double head = ends[skeleton.FindBone("head")].y();
  EXPECT_GT(head, 1.3);  // Y is up; the subject is upright
  EXPECT_LT(head, 1.9);
}

}  // namespace
}  // namespace stylemotion::mocap
