#include "client/bvh_recorder.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/mocap/bvh.h"
#include "models/mocap/skeleton.h"
#include "tests/client/bvh_check.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

std::string DataDir() {
  const char* dir = std::getenv("STYLEMOTION_DATA_DIR");
  EXPECT_NE(dir, nullptr)
      << "STYLEMOTION_DATA_DIR is not set (run through ctest)";
  return dir == nullptr ? std::string() : std::string(dir);
}

void SetVec3(const Vec3& v, v1::Vec3* out) {
  out->set_x(static_cast<float>(v.x()));
  out->set_y(static_cast<float>(v.y()));
  out->set_z(static_cast<float>(v.z()));
}

void SetQuat(const Mat3& r, v1::Quat* out) {
  Quat q(r);
  q.normalize();
  out->set_w(static_cast<float>(q.w()));
  out->set_x(static_cast<float>(q.x()));
  out->set_y(static_cast<float>(q.y()));
  out->set_z(static_cast<float>(q.z()));
}

// The skeleton the way the server describes it (server/conversions.cc
// FillSkeleton): a joint sits at the end of its parent bone, leaves carry an
// end offset.
v1::Skeleton ToProtoSkeleton(const mocap::Skeleton& skeleton) {
  v1::Skeleton out;
  const int n = skeleton.num_bones();
  std::vector<bool> has_children(n, false);
  for (int b = 1; b < n; ++b) has_children[skeleton.bones[b].parent] = true;
  for (int b = 0; b < n; ++b) {
    const mocap::Bone& bone = skeleton.bones[b];
    v1::Joint* joint = out.add_joints();
    joint->set_name(bone.name);
    joint->set_parent(bone.parent);
    SetVec3(bone.parent < 0 ? Vec3::Zero()
                            : skeleton.bones[bone.parent].bone_vector,
            joint->mutable_rest_offset());
    SetVec3(has_children[b] ? Vec3::Zero() : bone.bone_vector,
            out.add_end_offsets());
  }
  out.set_euler_order("ZXY");
  out.set_coordinates(v1::COORDINATE_SYSTEM_NATIVE);
  return out;
}

// A frame as the server sends it for a pose row.
v1::Frame ToProtoFrame(const mocap::Skeleton& skeleton, const double* pose,
                       int index) {
  v1::Frame frame;
  frame.set_index(index);
  SetVec3(Vec3(pose[0], pose[1], pose[2]), frame.mutable_root_position());
  for (int b = 0; b < skeleton.num_bones(); ++b) {
    SetQuat(mocap::LocalRotation(skeleton, b, pose),
            frame.add_joint_rotations());
  }
  *frame.mutable_root_rotation() = frame.joint_rotations(0);
  for (const Vec3& p : mocap::JointWorldPositions(skeleton, pose)) {
    SetVec3(p, frame.add_world_positions());
  }
  return frame;
}

class BvhRecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<mocap::Skeleton> skeleton =
        mocap::ReadAsf(DataDir() + "/105.asf");
    ASSERT_TRUE(skeleton.ok()) << skeleton.status();
    skeleton_ = *std::move(skeleton);
    proto_skeleton_ = ToProtoSkeleton(skeleton_);
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.6);
    poses_.resize(12, skeleton_.pose_size());
    for (int f = 0; f < poses_.rows(); ++f) {
      for (int c = 0; c < poses_.cols(); ++c) poses_(f, c) = noise(rng);
      poses_(f, 0) = 0.1 * f;
      poses_(f, 1) = 0.9;
      poses_(f, 2) = -0.05 * f;
      frames_.push_back(ToProtoFrame(skeleton_, poses_.row(f).data(), f));
    }
  }

  mocap::Skeleton skeleton_;
  v1::Skeleton proto_skeleton_;
  mocap::PoseMatrix poses_;
  std::vector<v1::Frame> frames_;
};

TEST_F(BvhRecorderTest, RoundTripMatchesWorldPositions) {
  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(proto_skeleton_, 30.0);
  ASSERT_TRUE(recorder.ok()) << recorder.status();
  for (const v1::Frame& frame : frames_)
    ASSERT_TRUE(recorder->AddFrame(frame).ok());
  EXPECT_EQ(recorder->num_frames(), 12);
  const std::string text = recorder->Format();
  EXPECT_LT(testing::MaxWorldPositionError(text, proto_skeleton_, frames_),
            1e-4);

  absl::StatusOr<mocap::BvhClip> clip = mocap::ParseBvh(text);
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_NEAR(clip->frame_time, 1.0 / 30.0, 1e-9);
  EXPECT_EQ(clip->joints[0].name, "root");
  EXPECT_THAT(clip->joints[0].channels,
              ::testing::ElementsAre("Xposition", "Yposition", "Zposition",
                                     "Zrotation", "Xrotation", "Yrotation"));
}

TEST_F(BvhRecorderTest, MatchesTheModelLibrarysBvhWriter) {
  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(proto_skeleton_, 30.0);
  ASSERT_TRUE(recorder.ok()) << recorder.status();
  for (const v1::Frame& frame : frames_)
    ASSERT_TRUE(recorder->AddFrame(frame).ok());
  absl::StatusOr<mocap::BvhClip> ours = mocap::ParseBvh(recorder->Format());
  absl::StatusOr<mocap::BvhClip> theirs =
      mocap::ParseBvh(mocap::FormatBvh(skeleton_, poses_, 30.0));
  ASSERT_TRUE(ours.ok()) << ours.status();
  ASSERT_TRUE(theirs.ok()) << theirs.status();
  ASSERT_EQ(ours->joints.size(), theirs->joints.size());
  for (size_t j = 0; j < ours->joints.size(); ++j) {
    EXPECT_EQ(ours->joints[j].name, theirs->joints[j].name);
    EXPECT_LT((ours->joints[j].offset - theirs->joints[j].offset).norm(), 1e-5);
  }
  for (int f = 0; f < poses_.rows(); ++f) {
    const std::vector<Vec3> a = mocap::BvhJointWorldPositions(*ours, f);
    const std::vector<Vec3> b = mocap::BvhJointWorldPositions(*theirs, f);
    ASSERT_EQ(a.size(), b.size());
    for (size_t j = 0; j < a.size(); ++j) EXPECT_LT((a[j] - b[j]).norm(), 1e-4);
  }
}

TEST_F(BvhRecorderTest, WritesTheFileAtomically) {
  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(proto_skeleton_, 120.0);
  ASSERT_TRUE(recorder.ok());
  ASSERT_TRUE(recorder->AddFrame(frames_[0]).ok());
  ASSERT_TRUE(recorder->Write("recorded.bvh").ok());
  absl::StatusOr<mocap::BvhClip> clip = mocap::ReadBvh("recorded.bvh");
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_EQ(clip->frames.rows(), 1);
  std::ifstream tmp("recorded.bvh.tmp");
  EXPECT_FALSE(tmp.good());
  EXPECT_FALSE(recorder->Write("no/such/dir/x.bvh").ok());
}

TEST(QuaternionToEulerZxyDegrees, RebuildsTheRotation) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-170.0, 170.0);
  for (int i = 0; i < 200; ++i) {
    const double z = angle(rng), x = angle(rng) / 2.0, y = angle(rng);
    const Mat3 r = mocap::AxisRotation(mocap::DofKind::kRz, z) *
                   mocap::AxisRotation(mocap::DofKind::kRx, x) *
                   mocap::AxisRotation(mocap::DofKind::kRy, y);
    const Quat q(r);
    const auto zxy = QuaternionToEulerZxyDegrees(q.w(), q.x(), q.y(), q.z());
    const Mat3 rebuilt = mocap::AxisRotation(mocap::DofKind::kRz, zxy[0]) *
                         mocap::AxisRotation(mocap::DofKind::kRx, zxy[1]) *
                         mocap::AxisRotation(mocap::DofKind::kRy, zxy[2]);
    EXPECT_LT((rebuilt - r).norm(), 1e-9) << z << " " << x << " " << y;
  }
  // Gimbal lock (x = 90 degrees) still rebuilds the rotation.
  const Mat3 r = mocap::AxisRotation(mocap::DofKind::kRz, 30) *
                 mocap::AxisRotation(mocap::DofKind::kRx, 90) *
                 mocap::AxisRotation(mocap::DofKind::kRy, 20);
  const Quat q(r);
  const auto zxy = QuaternionToEulerZxyDegrees(q.w(), q.x(), q.y(), q.z());
  const Mat3 rebuilt = mocap::AxisRotation(mocap::DofKind::kRz, zxy[0]) *
                       mocap::AxisRotation(mocap::DofKind::kRx, zxy[1]) *
                       mocap::AxisRotation(mocap::DofKind::kRy, zxy[2]);
  EXPECT_LT((rebuilt - r).norm(), 1e-6);
}

v1::Skeleton TwoJointSkeleton() {
  v1::Skeleton skeleton;
  v1::Joint* root = skeleton.add_joints();
  root->set_name("root");
  root->set_parent(-1);
  v1::Joint* child = skeleton.add_joints();
  child->set_name("child");
  child->set_parent(0);
  child->mutable_rest_offset()->set_y(1);
  skeleton.add_end_offsets();
  skeleton.add_end_offsets()->set_y(0.5);
  return skeleton;
}

TEST(BvhRecorder, RejectsBadSkeletons) {
  EXPECT_TRUE(BvhRecorder::Create(TwoJointSkeleton(), 30).ok());
  EXPECT_THAT(BvhRecorder::Create(v1::Skeleton(), 30).status().message(),
              HasSubstr("no joints"));
  EXPECT_THAT(BvhRecorder::Create(TwoJointSkeleton(), 0).status().message(),
              HasSubstr("fps"));
  v1::Skeleton s = TwoJointSkeleton();
  s.set_coordinates(v1::COORDINATE_SYSTEM_UNITY);
  EXPECT_THAT(BvhRecorder::Create(s, 30).status().message(),
              HasSubstr("native"));
  s = TwoJointSkeleton();
  s.mutable_joints(1)->set_parent(1);
  EXPECT_THAT(BvhRecorder::Create(s, 30).status().message(),
              HasSubstr("parents must come before"));
  s = TwoJointSkeleton();
  s.mutable_joints(1)->set_name("root");
  EXPECT_THAT(BvhRecorder::Create(s, 30).status().message(),
              HasSubstr("twice"));
  s = TwoJointSkeleton();
  s.add_end_offsets();
  EXPECT_THAT(BvhRecorder::Create(s, 30).status().message(),
              HasSubstr("end_offsets"));
  s = TwoJointSkeleton();
  s.mutable_joints(0)->set_parent(3);
  EXPECT_THAT(BvhRecorder::Create(s, 30).status().message(), HasSubstr("root"));
}

TEST(BvhRecorder, RejectsFramesThatDoNotFit) {
  absl::StatusOr<BvhRecorder> recorder =
      BvhRecorder::Create(TwoJointSkeleton(), 30);
  ASSERT_TRUE(recorder.ok());
  v1::Frame frame;
  frame.add_joint_rotations()->set_w(1);
  EXPECT_THAT(recorder->AddFrame(frame).message(),
              HasSubstr("1 joint_rotations"));
  frame.add_joint_rotations();  // all zero
  EXPECT_THAT(recorder->AddFrame(frame).message(), HasSubstr("zero"));
  frame.mutable_joint_rotations(1)->set_w(2);  // normalised
  EXPECT_TRUE(recorder->AddFrame(frame).ok());
  EXPECT_EQ(recorder->num_frames(), 1);
}

}  // namespace
}  // namespace stylemotion::client
