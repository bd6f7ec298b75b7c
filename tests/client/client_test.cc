// The client library's pure parts: status conversion, option checks and the
// requests built from options. The calls themselves are in session_test.cc.
#include "client/client.h"

#include <string>

#include "client/types.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

TEST(FromGrpcStatus, KeepsCodeAndMessage) {
  EXPECT_TRUE(FromGrpcStatus(grpc::Status::OK).ok());
  const absl::Status status = FromGrpcStatus(
      grpc::Status(grpc::StatusCode::NOT_FOUND, "unknown model 'x'"));
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(status.message(), "unknown model 'x'");
  EXPECT_EQ(StatusToString(status), "NOT_FOUND: unknown model 'x'");
  EXPECT_EQ(
      FromGrpcStatus(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "full"))
          .code(),
      absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(StatusToString(absl::OkStatus()), "OK");
}

LiveSession::Options GoodOptions() {
  LiveSession::Options options;
  options.model_id = "default_hfcrbm";
  options.style = {{"march", 0.5f}, {"quickwalk", 0.5f}};
  return options;
}

TEST(ValidateLiveSessionOptions, DefaultsWithAModelAndStyleAreValid) {
  EXPECT_TRUE(Validate(GoodOptions()).ok());
}

TEST(ValidateLiveSessionOptions, NamesTheOffendingField) {
  LiveSession::Options options = GoodOptions();
  options.model_id.clear();
  EXPECT_THAT(Validate(options).message(), HasSubstr("model_id"));
  options = GoodOptions();
  options.style.clear();
  EXPECT_THAT(Validate(options).message(), HasSubstr("style"));
  options = GoodOptions();
  options.style["march"] = -1;
  EXPECT_THAT(Validate(options).message(), HasSubstr("march"));
  options = GoodOptions();
  options.max_queued_frames = 0;
  EXPECT_THAT(Validate(options).message(), HasSubstr("max_queued_frames"));
  options = GoodOptions();
  options.seed_offset = -3;
  EXPECT_THAT(Validate(options).message(), HasSubstr("seed_offset = -3"));
  options = GoodOptions();
  options.deadline = absl::ZeroDuration();
  EXPECT_THAT(Validate(options).message(), HasSubstr("deadline"));
  options = GoodOptions();
  options.mode = static_cast<v1::InterpolationMode>(99);
  EXPECT_THAT(Validate(options).message(), HasSubstr("mode"));
  options = GoodOptions();
  options.hold_planted_feet = true;
  EXPECT_TRUE(Validate(options).ok());
  options.raw_motion = true;
  EXPECT_THAT(Validate(options).message(),
              HasSubstr("LiveSession::Options::hold_planted_feet = true"));
  EXPECT_THAT(Validate(options).message(),
              HasSubstr("Violated constraint: false with raw_motion"));
}

TEST(ToOpenRequest, CarriesEveryOption) {
  LiveSession::Options options = GoodOptions();
  options.mode = v1::INTERPOLATION_MODE_STYLE_LABEL;
  options.seed_clip = "march";
  options.seed_offset = 7;
  options.pacing = v1::PACING_AS_FAST_AS_READ;
  options.frame_limit = 99;
  options.rng_seed = 1234;
  options.coordinates = v1::COORDINATE_SYSTEM_UNREAL;
  options.include_exp_map = true;
  options.include_world_positions = true;
  options.gibbs_iterations = 10;
  const v1::SessionRequest request = ToOpenRequest(options);
  ASSERT_TRUE(request.has_open());
  const v1::OpenSession& open = request.open();
  EXPECT_EQ(open.model_id(), "default_hfcrbm");
  ASSERT_EQ(open.style_size(), 2);
  EXPECT_EQ(open.style(0).style(), "march");
  EXPECT_FLOAT_EQ(open.style(1).weight(), 0.5f);
  EXPECT_EQ(open.mode(), v1::INTERPOLATION_MODE_STYLE_LABEL);
  EXPECT_EQ(open.seed().clip(), "march");
  EXPECT_EQ(open.seed().offset(), 7);
  EXPECT_EQ(open.pacing(), v1::PACING_AS_FAST_AS_READ);
  EXPECT_EQ(open.frame_limit(), 99u);
  ASSERT_TRUE(open.has_rng_seed());
  EXPECT_EQ(open.rng_seed().value(), 1234u);
  EXPECT_EQ(open.coordinates(), v1::COORDINATE_SYSTEM_UNREAL);
  EXPECT_TRUE(open.include_exp_map());
  EXPECT_TRUE(open.include_world_positions());
  EXPECT_EQ(open.gibbs_iterations(), 10);
  EXPECT_FALSE(open.raw_motion());
  EXPECT_FALSE(open.hold_planted_feet());
  options.hold_planted_feet = true;
  EXPECT_TRUE(ToOpenRequest(options).open().hold_planted_feet());

  options.rng_seed.reset();
  EXPECT_FALSE(ToOpenRequest(options).open().has_rng_seed());
}

TEST(BakeOptions, ValidateAndRequest) {
  BakeOptions options;
  options.model_id = "default_fcrbm";
  options.schedule = {
      {absl::ZeroDuration(), {{"march", 1.0f}}, absl::ZeroDuration()},
      {absl::Seconds(2), {{"sadwalk", 1.0f}}, absl::Milliseconds(500)}};
  options.duration = absl::Seconds(4);
  ASSERT_TRUE(Validate(options).ok());
  const v1::BakeRequest request = ToBakeRequest(options);
  EXPECT_EQ(request.model_id(), "default_fcrbm");
  ASSERT_EQ(request.schedule_size(), 2);
  EXPECT_DOUBLE_EQ(request.schedule(1).time_seconds(), 2.0);
  EXPECT_FLOAT_EQ(request.schedule(1).transition_seconds(), 0.5f);
  EXPECT_EQ(request.schedule(1).style(0).style(), "sadwalk");
  EXPECT_DOUBLE_EQ(request.duration_seconds(), 4.0);
  EXPECT_FALSE(request.has_rng_seed());
  EXPECT_FALSE(request.hold_planted_feet());
  options.hold_planted_feet = true;
  EXPECT_TRUE(ToBakeRequest(options).hold_planted_feet());
  options.raw_motion = true;
  EXPECT_THAT(Validate(options).message(), HasSubstr("hold_planted_feet"));
  options.raw_motion = false;

  options.duration = absl::ZeroDuration();
  EXPECT_THAT(Validate(options).message(), HasSubstr("duration"));
  options.duration = absl::Seconds(1);
  options.schedule.clear();
  EXPECT_THAT(Validate(options).message(), HasSubstr("schedule"));
}

TEST(Types, NamesRoundTrip) {
  for (auto mode : {v1::INTERPOLATION_MODE_MULTI_PATH,
                    v1::INTERPOLATION_MODE_STYLE_LABEL}) {
    EXPECT_EQ(StringToInterpolationMode(InterpolationModeToString(mode)), mode);
  }
  EXPECT_EQ(StringToInterpolationMode("MultiPath"),
            v1::INTERPOLATION_MODE_MULTI_PATH);
  EXPECT_FALSE(StringToInterpolationMode("sideways").has_value());
  for (auto c : {v1::COORDINATE_SYSTEM_NATIVE, v1::COORDINATE_SYSTEM_UNITY,
                 v1::COORDINATE_SYSTEM_UNREAL}) {
    EXPECT_EQ(StringToCoordinateSystem(CoordinateSystemToString(c)), c);
  }
  EXPECT_FALSE(StringToCoordinateSystem("mars").has_value());
  EXPECT_STREQ(ModelKindToString(v1::MODEL_KIND_HFCRBM), "HFCRBM");
  EXPECT_STREQ(PacingToString(v1::PACING_AS_FAST_AS_READ), "fast");
}

TEST(LiveSession, OpeningAgainstNoServerEndsUnavailable) {
  ClientOptions client_options;
  client_options.rpc_timeout = absl::Seconds(2);
  StyleMotionClient client("127.0.0.1:1", client_options);
  EXPECT_EQ(client.ListModels().status().code(),
            absl::StatusCode::kUnavailable);
  auto session = client.OpenSession(GoodOptions());
  ASSERT_TRUE(session.ok()) << session.status();
  EXPECT_EQ((*session)->WaitStarted(absl::Seconds(10)).status().code(),
            absl::StatusCode::kUnavailable);
  const std::optional<absl::Status> status =
      (*session)->AwaitFor(absl::Seconds(10));
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE((*session)->finished());
  v1::Frame frame;
  EXPECT_FALSE((*session)->NextFrame(&frame, absl::Milliseconds(10)));
  EXPECT_EQ((*session)->SetStyle({{"march", 1.0f}}).code(),
            absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace stylemotion::client
