#include "server/conversions.h"

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "models/generate/generator.h"
#include "models/mocap/skeleton.h"
#include "server/frame_output.h"
#include "server/requests.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

using ::testing::HasSubstr;
using testing::LoadModels;

Vec3 ToVec3(const v1::Vec3& v) { return Vec3(v.x(), v.y(), v.z()); }
Quat ToQuat(const v1::Quat& q) { return Quat(q.w(), q.x(), q.y(), q.z()); }

Mat3 RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Quat q(normal(*rng), normal(*rng), normal(*rng), normal(*rng));
  return q.normalized().toRotationMatrix();
}

void ExpectNear(const Vec3& a, const Vec3& b, double tolerance) {
  EXPECT_NEAR((a - b).norm(), 0.0, tolerance)
      << "a = " << a.transpose() << ", b = " << b.transpose();
}

TEST(CoordinateTransform, NativeIsIdentity) {
  const CoordinateTransform t = TransformFor(CoordinateSystem::kNative);
  ExpectNear(ConvertPosition(t, Vec3(1, 2, 3)), Vec3(1, 2, 3), 1e-12);
}

TEST(CoordinateTransform, UnityMirrorsTheLateralAxisAndKeepsMetres) {
  const CoordinateTransform t = TransformFor(CoordinateSystem::kUnity);
  ExpectNear(ConvertPosition(t, Vec3(1, 2, 3)), Vec3(-1, 2, 3), 1e-12);
  EXPECT_NEAR(t.basis.determinant(), -1.0, 1e-12);  // a handedness change
  // A turn about up by +a is a turn about up by -a in the mirrored frame.
  const double a = 0.7;
  const Mat3 native = Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix();
  const Mat3 unity = ConvertRotation(t, native);
  EXPECT_TRUE(unity.isApprox(
      Eigen::AngleAxisd(-a, Vec3::UnitY()).toRotationMatrix(), 1e-12));
}

TEST(CoordinateTransform, UnrealIsZUpXForwardCentimetres) {
  const CoordinateTransform t = TransformFor(CoordinateSystem::kUnreal);
  ExpectNear(ConvertPosition(t, Vec3(0, 1, 0)), Vec3(0, 0, 100), 1e-12);  // up
  ExpectNear(ConvertPosition(t, Vec3(0, 0, 1)), Vec3(100, 0, 0),
             1e-12);  // forward
  ExpectNear(ConvertPosition(t, Vec3(1, 0, 0)), Vec3(0, -100, 0),
             1e-12);  // left
  ExpectNear(ConvertPosition(t, Vec3(1, 2, 3)), Vec3(300, -100, 200), 1e-12);
  EXPECT_NEAR(t.basis.determinant(), -1.0, 1e-12);
}

TEST(CoordinateTransform, ConvertedRotationsAreProperAndCommuteWithPositions) {
  std::mt19937 rng(3);
  for (CoordinateSystem system :
       {CoordinateSystem::kNative, CoordinateSystem::kUnity,
        CoordinateSystem::kUnreal}) {
    const CoordinateTransform t = TransformFor(system);
    for (int i = 0; i < 20; ++i) {
      const Mat3 r = RandomRotation(&rng);
      const Mat3 converted = ConvertRotation(t, r);
      EXPECT_NEAR(converted.determinant(), 1.0, 1e-9);
      EXPECT_TRUE((converted * converted.transpose()).isIdentity(1e-9));
      const Vec3 v(0.3, -1.2, 0.8);
      ExpectNear(converted * ConvertPosition(t, v), ConvertPosition(t, r * v),
                 1e-9);
      // The quaternion is unit, w >= 0, and rotates like the matrix.
      const Quat q = RotationToQuat(converted);
      EXPECT_NEAR(q.norm(), 1.0, 1e-12);
      EXPECT_GE(q.w(), 0.0);
      EXPECT_TRUE(q.toRotationMatrix().isApprox(converted, 1e-9));
    }
  }
}

TEST(ToGrpcStatus, KeepsCodeAndMessage) {
  const grpc::Status status =
      ToGrpcStatus(absl::NotFoundError("open.model_id = 'x' is unknown"));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(status.error_message(), "open.model_id = 'x' is unknown");
  EXPECT_TRUE(ToGrpcStatus(absl::OkStatus()).ok());
  EXPECT_EQ(ToGrpcStatus(absl::ResourceExhaustedError("full")).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
}

class FrameConversionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    registry_ = LoadModels();
    ASSERT_NE(registry_, nullptr);
    hosted_ = registry_->Find("default_hfcrbm");
    ASSERT_NE(hosted_, nullptr);
    GeneratorOptions options;
    options.style.assign(hosted_->model->num_styles(), 0.0f);
    options.style[0] = 1;
    options.seed_clip = hosted_->model->seed_clips.front().name;
    options.gibbs_iterations = 5;
    auto generator = Generator::Create(hosted_->model, options);
    ASSERT_TRUE(generator.ok()) << generator.status();
    for (int i = 0; i < 5; ++i) (*generator)->Step(&frame_);
  }

  std::unique_ptr<ModelRegistry> registry_;
  const HostedModel* hosted_ = nullptr;
  GeneratedFrame frame_;
};

// Forward kinematics on the converted skeleton and rotations reproduces the
// converted world positions: offsets, rotations and positions went through one
// basis change.
TEST_F(FrameConversionTest, WorldPositionsMatchForwardKinematicsInEverySystem) {
  for (CoordinateSystem system :
       {CoordinateSystem::kNative, CoordinateSystem::kUnity,
        CoordinateSystem::kUnreal}) {
    SCOPED_TRACE(CoordinateSystemToString(system));
    v1::Skeleton skeleton;
    FillSkeleton(hosted_->model->skeleton, system, &skeleton);
    FrameOptions options;
    options.coordinates = system;
    options.include_world_positions = true;
    options.include_exp_map = true;
    v1::Frame frame;
    FillFrame(*hosted_->model, frame_, options, &frame);
    const int n = skeleton.joints_size();
    ASSERT_EQ(n, 31);
    ASSERT_EQ(frame.joint_rotations_size(), n);
    ASSERT_EQ(frame.world_positions_size(), n);
    ASSERT_EQ(skeleton.end_offsets_size(), n);
    EXPECT_EQ(frame.index(), 4u);
    EXPECT_NEAR(frame.time_seconds(), 4 / 30.0, 1e-9);
    // exp_map stays native: it is the PoseFrame layout.
    ASSERT_EQ(frame.exp_map_size(), static_cast<int>(frame_.pose.size()));
    EXPECT_FLOAT_EQ(frame.exp_map(0), static_cast<float>(frame_.pose[0]));
    EXPECT_TRUE(ToQuat(frame.joint_rotations(0))
                    .isApprox(ToQuat(frame.root_rotation()), 1e-7));

    const double scale = system == CoordinateSystem::kUnreal ? 100 : 1;
    std::vector<Vec3> start(n);
    std::vector<Quat> world(n);
    std::vector<Vec3> bone(n, Vec3::Zero());
    for (int b = 0; b < n; ++b) {
      const int parent = skeleton.joints(b).parent();
      if (parent >= 0) bone[parent] = ToVec3(skeleton.joints(b).rest_offset());
    }
    for (int b = 0; b < n; ++b) {
      const v1::Joint& joint = skeleton.joints(b);
      const Quat local = ToQuat(frame.joint_rotations(b));
      EXPECT_NEAR(local.norm(), 1.0, 1e-5);
      if (joint.parent() < 0) {
        start[b] = ToVec3(frame.root_position());
        world[b] = local;
      } else {
        ASSERT_LT(joint.parent(), b);
        start[b] = start[joint.parent()] +
                   world[joint.parent()] * ToVec3(joint.rest_offset());
        world[b] = world[joint.parent()] * local;
      }
      const Vec3 end_offset = ToVec3(skeleton.end_offsets(b));
      const Vec3 vector = end_offset.norm() > 0 ? end_offset : bone[b];
      const Vec3 end = b == 0 ? start[b] : Vec3(start[b] + world[b] * vector);
      ExpectNear(end, ToVec3(frame.world_positions(b)), 2e-4 * scale);
    }
  }
}

TEST_F(FrameConversionTest, UnityFrameMirrorsTheNativeFrame) {
  FrameOptions native_options, unity_options;
  native_options.include_world_positions =
      unity_options.include_world_positions = true;
  unity_options.coordinates = CoordinateSystem::kUnity;
  v1::Frame native, unity;
  FillFrame(*hosted_->model, frame_, native_options, &native);
  FillFrame(*hosted_->model, frame_, unity_options, &unity);
  for (int b = 0; b < native.world_positions_size(); ++b) {
    const Vec3 n = ToVec3(native.world_positions(b));
    const Vec3 u = ToVec3(unity.world_positions(b));
    EXPECT_NEAR(u.x(), -n.x(), 1e-6);
    EXPECT_NEAR(u.y(), n.y(), 1e-6);
    EXPECT_NEAR(u.z(), n.z(), 1e-6);
  }
  EXPECT_NEAR(unity.root_position().x(), -native.root_position().x(), 1e-6);
}

TEST_F(FrameConversionTest, FrameStyleListsWeightsInEffectAboveZero) {
  v1::Frame frame;
  FillFrame(*hosted_->model, frame_, {}, &frame);
  ASSERT_EQ(frame.style_size(), 1);
  EXPECT_EQ(frame.style(0).style(), hosted_->model->style_names[0]);
  EXPECT_FLOAT_EQ(frame.style(0).weight(), 1.0f);
}

TEST_F(FrameConversionTest, SkeletonHasRootFirstAndEndSitesOnLeavesOnly) {
  v1::Skeleton skeleton;
  FillSkeleton(hosted_->model->skeleton, CoordinateSystem::kNative, &skeleton);
  EXPECT_EQ(skeleton.joints(0).name(), "root");
  EXPECT_EQ(skeleton.joints(0).parent(), -1);
  EXPECT_EQ(skeleton.euler_order(), "ZXY");
  std::vector<bool> has_children(skeleton.joints_size(), false);
  for (const v1::Joint& joint : skeleton.joints()) {
    if (joint.parent() >= 0) has_children[joint.parent()] = true;
  }
  for (int b = 0; b < skeleton.joints_size(); ++b) {
    if (has_children[b]) {
      EXPECT_EQ(ToVec3(skeleton.end_offsets(b)).norm(), 0.0);
    }
  }
}

TEST(SessionConfigFromProto, DefaultsAreMultiPathRealTimeNative) {
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  ASSERT_NE(registry, nullptr);
  v1::SessionRequest request = testing::OpenRequest("quickwalk");
  request.mutable_open()->clear_pacing();
  auto config = SessionConfigFromProto(request.open(), *registry);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->generator.mode, InterpolationMode::kMultiPath);
  EXPECT_EQ(config->pacing, Pacing::kRealTime);
  EXPECT_EQ(config->frame.coordinates, CoordinateSystem::kNative);
  EXPECT_EQ(config->generator.seed_clip,
            "quickwalk");  // the first style's clip
  EXPECT_TRUE(config->rng_seed_given);
  EXPECT_EQ(config->generator.rng_seed, 7u);
}

// The cleanup's root stage by default, its leg stage on request, neither with
// raw_motion or for a model without feet; asking for both is an error.
// The request's 0 is resolved once, here, and the resolved count (the model's
// default included) is what the session limit applies to.
TEST(SessionConfigFromProto, GibbsCountIsResolvedAndLimitedAtTheBoundary) {
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  ASSERT_NE(registry, nullptr);
  v1::SessionRequest request = testing::OpenRequest("march");
  v1::OpenSession& open = *request.mutable_open();
  open.set_gibbs_iterations(0);
  const HostedModel* hosted = registry->Find(open.model_id());
  ASSERT_NE(hosted, nullptr);
  const int model_default = hosted->model->defaults.gibbs_iterations.value();
  auto config = SessionConfigFromProto(open, *registry);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->generator.gibbs_iterations, model_default);

  config = SessionConfigFromProto(open, *registry, model_default - 1);
  EXPECT_EQ(config.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(config.status().message()),
              HasSubstr(absl::StrCat("open.gibbs_iterations = 0 (the model's "
                                     "default, ",
                                     model_default, ") exceeds")));

  open.set_gibbs_iterations(7);
  config = SessionConfigFromProto(open, *registry, model_default - 1);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->generator.gibbs_iterations, 7);
}

TEST(SessionConfigFromProto, FootContactCleanupFollowsTheRequestAndTheModel) {
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  ASSERT_NE(registry, nullptr);
  v1::SessionRequest request = testing::OpenRequest("march");
  v1::OpenSession& open = *request.mutable_open();
  auto config = SessionConfigFromProto(open, *registry);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_TRUE(config->generator.foot_contact_cleanup);
  EXPECT_FALSE(config->generator.hold_planted_feet);

  open.set_hold_planted_feet(true);
  config = SessionConfigFromProto(open, *registry);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_TRUE(config->generator.foot_contact_cleanup);
  EXPECT_TRUE(config->generator.hold_planted_feet);

  open.set_raw_motion(true);
  config = SessionConfigFromProto(open, *registry);
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(config.status().message().find("open.hold_planted_feet"),
            std::string::npos)
      << config.status();

  open.set_hold_planted_feet(false);
  config = SessionConfigFromProto(open, *registry);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_FALSE(config->generator.foot_contact_cleanup);

  // A model without foot bones: no cleanup, and the hold is not applied.
  const HostedModel* hosted = registry->Find(open.model_id());
  ASSERT_NE(hosted, nullptr);
  auto footless = std::make_shared<StyleModel>(*hosted->model);
  footless->foot_contact = nullptr;
  ModelRegistry footless_registry({{open.model_id(), "", footless, {}}});
  open.set_raw_motion(false);
  open.set_hold_planted_feet(true);
  config = SessionConfigFromProto(open, footless_registry);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_FALSE(config->generator.foot_contact_cleanup);
  EXPECT_FALSE(config->generator.hold_planted_feet);
}

}  // namespace
}  // namespace stylemotion::server
