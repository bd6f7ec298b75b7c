// Foot-contact cleanup as served: on by default for models with feet (the root
// stage), its leg stage on request (hold_planted_feet), reported in ModelInfo /
// SessionStarted / BakeResponse, off with raw_motion, and equal to
// models/motion/foot_contact.h applied to the raw stream.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "models/io/model_file.h"
#include "models/motion/foot_contact.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

using testing::Connect;
using testing::OpenRequest;
using testing::SessionCall;
using testing::StartServer;
using testing::Weight;

class FootContactServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = StartServer(ServerOptions{}).release();
    ASSERT_NE(server_, nullptr);
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    channel_ = Connect(server_->port());
  }

  // A fast 50/50 march + quickwalk multi-path session of `frames` frames with
  // exp-map channels.
  std::vector<v1::Frame> Stream(bool raw_motion, bool hold_planted_feet,
                                int frames, v1::SessionStarted* started) {
    v1::SessionRequest open = OpenRequest("march", v1::PACING_AS_FAST_AS_READ,
                                          frames, /*rng_seed=*/11);
    *open.mutable_open()->add_style() = Weight("quickwalk", 1);
    open.mutable_open()->set_mode(v1::INTERPOLATION_MODE_MULTI_PATH);
    open.mutable_open()->set_include_exp_map(true);
    open.mutable_open()->set_raw_motion(raw_motion);
    open.mutable_open()->set_hold_planted_feet(hold_planted_feet);
    SessionCall call(channel_);
    EXPECT_TRUE(call.Write(open));
    std::vector<v1::Frame> out;
    v1::Frame frame;
    while (call.ReadFrame(&frame)) out.push_back(frame);
    EXPECT_TRUE(call.Finish().ok());
    *started = call.started();
    return out;
  }

  static AnimationServer* server_;
  std::shared_ptr<grpc::Channel> channel_;
};

AnimationServer* FootContactServiceTest::server_ = nullptr;

TEST_F(FootContactServiceTest, DefaultModelsOfferIt) {
  auto stub = v1::AnimationService::NewStub(channel_);
  grpc::ClientContext context;
  v1::ListModelsResponse response;
  ASSERT_TRUE(stub->ListModels(&context, {}, &response).ok());
  ASSERT_GT(response.models_size(), 0);
  for (const v1::ModelInfo& info : response.models()) {
    EXPECT_TRUE(info.foot_contact_cleanup()) << info.id();
  }
}

// Which pose channels a cleanup may change: the root's ground position, and
// with the leg stage the thighs and shins.
MatrixD ExpMapRows(const std::vector<v1::Frame>& frames) {
  MatrixD poses(frames.size(), frames[0].exp_map_size());
  for (int t = 0; t < poses.rows(); ++t) {
    for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frames[t].exp_map(c);
  }
  return poses;
}

TEST_F(FootContactServiceTest, SessionsAreCleanedUnlessTheyAskForRawMotion) {
  constexpr int kFrames = 90;
  auto model = ReadModelFile(testing::ModelsDir() + "/default_hfcrbm.smm");
  ASSERT_TRUE(model.ok()) << model.status();
  ASSERT_NE(model->foot_contact, nullptr);
  v1::SessionStarted raw_started;
  const std::vector<v1::Frame> raw =
      Stream(/*raw_motion=*/true, false, kFrames, &raw_started);
  EXPECT_FALSE(raw_started.foot_contact_cleanup());
  EXPECT_FALSE(raw_started.hold_planted_feet());
  ASSERT_EQ(raw.size(), static_cast<size_t>(kFrames));
  const MatrixD raw_poses = ExpMapRows(raw);

  for (bool hold : {false, true}) {
    SCOPED_TRACE(hold ? "hold_planted_feet" : "default");
    v1::SessionStarted started;
    const std::vector<v1::Frame> cleaned =
        Stream(/*raw_motion=*/false, hold, kFrames, &started);
    EXPECT_TRUE(started.foot_contact_cleanup());
    EXPECT_EQ(started.hold_planted_feet(), hold);
    ASSERT_EQ(cleaned.size(), static_cast<size_t>(kFrames));
    // The root moves on the ground (foot_contact_test checks what each
    // stage changes);
    double max_ground_change = 0;
    for (int t = 0; t < kFrames; ++t) {
      ASSERT_EQ(cleaned[t].exp_map_size(), raw[t].exp_map_size());
      for (int c : {0, 2}) {
        max_ground_change = std::max(
            max_ground_change,
            std::abs(double{cleaned[t].exp_map(c)} - raw[t].exp_map(c)));
      }
    }
    EXPECT_GT(max_ground_change, 0.01);

    // And it is models/motion/foot_contact.h applied to the raw stream (float
    // channels: 1e-4 m and 1e-4 rad).
    FootContactOptions options;
    options.hold_planted_feet = hold;
    const MatrixD expected = CleanFootContact(
        model->skeleton, *model->foot_contact, raw_poses, options);
    for (int t = 0; t < kFrames; ++t) {
      for (int c = 0; c < raw_poses.cols(); ++c) {
        EXPECT_NEAR(cleaned[t].exp_map(c), expected(t, c), 1e-4)
            << t << " " << c;
      }
    }
  }
}

TEST_F(FootContactServiceTest, HoldingFeetWithRawMotionIsRefused) {
  v1::SessionRequest open =
      OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 30, /*rng_seed=*/11);
  open.mutable_open()->set_raw_motion(true);
  open.mutable_open()->set_hold_planted_feet(true);
  SessionCall call(channel_);
  EXPECT_TRUE(call.Write(open));
  v1::Frame frame;
  EXPECT_FALSE(call.ReadFrame(&frame));
  const grpc::Status status = call.Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find(
                "open.hold_planted_feet is a stage of the foot-contact "
                "cleanup, which open.raw_motion turns off"),
            std::string::npos)
      << status.error_message();
}

TEST_F(FootContactServiceTest, BakeReportsIt) {
  auto stub = v1::AnimationService::NewStub(channel_);
  for (const auto& [raw, hold] :
       {std::pair{false, false}, std::pair{false, true},
        std::pair{true, false}}) {
    v1::BakeRequest request;
    request.set_model_id("default_hfcrbm");
    v1::StyleKey* key = request.add_schedule();
    *key->add_style() = Weight("march", 1);
    request.set_duration_seconds(1);
    request.set_gibbs_iterations(10);
    request.set_raw_motion(raw);
    request.set_hold_planted_feet(hold);
    grpc::ClientContext context;
    v1::BakeResponse response;
    ASSERT_TRUE(stub->Bake(&context, request, &response).ok());
    EXPECT_EQ(response.foot_contact_cleanup(), !raw);
    EXPECT_EQ(response.hold_planted_feet(), hold);
    EXPECT_EQ(response.frames_size(), 30);
  }
  v1::BakeRequest contradictory;
  contradictory.set_model_id("default_hfcrbm");
  *contradictory.add_schedule()->add_style() = Weight("march", 1);
  contradictory.set_duration_seconds(1);
  contradictory.set_raw_motion(true);
  contradictory.set_hold_planted_feet(true);
  grpc::ClientContext context;
  v1::BakeResponse response;
  const grpc::Status status = stub->Bake(&context, contradictory, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("hold_planted_feet is a stage"),
            std::string::npos)
      << status.error_message();
}

}  // namespace
}  // namespace stylemotion::server
