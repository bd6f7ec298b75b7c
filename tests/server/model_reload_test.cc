// Reloading the model directory under a live server (AnimationServer::
// ReloadModels, SIGHUP in main.cc): open sessions go on with the model they
// opened with, frame for frame; new sessions, bakes and discovery see the new
// set; a withdrawn model's memory is freed once its last session ends; a
// reload of an unusable directory changes nothing.
#include "server/server.h"  // first: httplib's <resolv.h> defines _res,
                            // a parameter name in Eigen

#include <httplib.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

namespace fs = std::filesystem;
using testing::Connect;
using testing::OpenRequest;
using testing::SessionCall;
using testing::WaitFor;

class ModelReloadTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir();
    Deploy("default_hfcrbm.smm", "default_hfcrbm.smm");
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(dir_);
  }

  // Copies a committed model into the directory as `name`, written elsewhere
  // and renamed into place, as a deployment does.
  void Deploy(const std::string& source, const std::string& name) {
    const fs::path partial = dir_ / (name + ".partial");
    fs::copy_file(fs::path(testing::ModelsDir()) / source, partial,
                  fs::copy_options::overwrite_existing);
    fs::rename(partial, dir_ / name);
  }

  void StartServer(const std::string& metrics_address = "") {
    ServerOptions options;
    options.address = "127.0.0.1:0";
    options.models_dir = dir_.string();
    options.metrics_address = metrics_address;
    absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
        ModelRegistry::LoadDirectory(dir_.string());
    ASSERT_TRUE(registry.ok()) << registry.status();
    absl::StatusOr<std::unique_ptr<AnimationServer>> server =
        AnimationServer::Start(options, *std::move(registry));
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    channel_ = Connect(server_->port());
  }

  std::vector<std::string> ListedIds() {
    auto stub = v1::AnimationService::NewStub(channel_);
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
    v1::ListModelsResponse response;
    EXPECT_TRUE(stub->ListModels(&context, {}, &response).ok());
    std::vector<std::string> ids;
    for (const v1::ModelInfo& info : response.models())
      ids.push_back(info.id());
    return ids;
  }

  grpc::Status Describe(const std::string& id) {
    auto stub = v1::AnimationService::NewStub(channel_);
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
    v1::DescribeModelRequest request;
    request.set_model_id(id);
    v1::ModelInfo info;
    return stub->DescribeModel(&context, request, &info);
  }

  std::weak_ptr<const StyleModel> Hosted(const std::string& id) {
    const HostedModel* hosted = server_->models()->Find(id);
    EXPECT_NE(hosted, nullptr) << id;
    return hosted == nullptr ? std::weak_ptr<const StyleModel>()
                             : hosted->model;
  }

  // `count` frames of a session, without their wall-clock due times and
  // lateness.
  static std::vector<std::string> ReadFrames(SessionCall& call, int count) {
    std::vector<std::string> frames;
    v1::Frame frame;
    while (static_cast<int>(frames.size()) < count && call.ReadFrame(&frame)) {
      frame.clear_due_unix_micros();
      frame.clear_lateness_seconds();
      frames.push_back(frame.SerializeAsString());
    }
    return frames;
  }

  fs::path dir_;
  std::unique_ptr<AnimationServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(ModelReloadTest, OpenSessionsKeepTheirModelFrameForFrame) {
  ASSERT_NO_FATAL_FAILURE(StartServer());
  // Real time, so that the stream is still being generated after the reload
  // (a fast session would be done, its frames in flight, before it), and long
  // enough that it is whatever the reload takes.
  constexpr int kFrames = 30;
  const v1::SessionRequest open =
      OpenRequest("march", v1::PACING_REAL_TIME, 30 * 60);
  // The first frames a session gets with no reload.
  std::vector<std::string> expected;
  {
    SessionCall call(channel_);
    ASSERT_TRUE(call.Write(open));
    expected = ReadFrames(call, kFrames);
  }
  ASSERT_EQ(expected.size(), static_cast<size_t>(kFrames));

  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(open));
  std::vector<std::string> frames = ReadFrames(call, 5);
  const std::weak_ptr<const StyleModel> old_model = Hosted("default_hfcrbm");

  // Another model under the same id, and a new one.
  Deploy("default_fcrbm.smm", "default_hfcrbm.smm");
  Deploy("default_fcrbm.smm", "second.smm");
  absl::StatusOr<ModelLoadSummary> summary = server_->ReloadModels();
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->replaced, std::vector<std::string>{"default_hfcrbm"});
  EXPECT_EQ(summary->added, std::vector<std::string>{"second"});
  EXPECT_EQ(ListedIds(),
            (std::vector<std::string>{"default_hfcrbm", "second"}));
  EXPECT_TRUE(Describe("second").ok());
  EXPECT_NE(Hosted("default_hfcrbm").lock(), old_model.lock());

  // The open session goes on with the version it opened with, and its frames
  // are those it would have had with no reload.
  for (std::string& frame : ReadFrames(call, kFrames - 5))
    frames.push_back(std::move(frame));
  EXPECT_EQ(frames, expected);
  EXPECT_FALSE(old_model.expired());
  call.Cancel();
  call.Finish();
  // Its last session gone, nothing holds the old version any more.
  EXPECT_TRUE(WaitFor([&] { return old_model.expired(); }))
      << old_model.use_count() << " owners left";

  // New sessions open on the new version.
  SessionCall fresh(channel_);
  ASSERT_TRUE(fresh.Write(open));
  const std::vector<std::string> fresh_frames = ReadFrames(fresh, kFrames);
  EXPECT_EQ(fresh_frames.size(), static_cast<size_t>(kFrames));
  EXPECT_NE(fresh_frames, expected);
  EXPECT_EQ(fresh.started().kind(), v1::MODEL_KIND_FCRBM);
}

TEST_F(ModelReloadTest,
       AModelWithdrawnAfterItsSessionsEndedIsFreedAtTheReload) {
  Deploy("default_hfcrbm.smm", "withdrawn.smm");
  ASSERT_NO_FATAL_FAILURE(StartServer());
  v1::SessionRequest open =
      OpenRequest("march", v1::PACING_AS_FAST_AS_READ, /*frame_limit=*/10);
  open.mutable_open()->set_model_id("withdrawn");
  {
    SessionCall call(channel_);
    ASSERT_TRUE(call.Write(open));
    EXPECT_EQ(ReadFrames(call, 10).size(), 10u);
    EXPECT_TRUE(call.Finish().ok());
  }
  ASSERT_TRUE(
      WaitFor([&] { return server_->service().active_sessions() == 0; }));
  const std::weak_ptr<const StyleModel> withdrawn = Hosted("withdrawn");
  fs::remove(dir_ / "withdrawn.smm");
  ASSERT_TRUE(server_->ReloadModels().ok());
  // The generation threads' steppers for it go with the reload.
  EXPECT_TRUE(WaitFor([&] { return withdrawn.expired(); }))
      << withdrawn.use_count() << " owners left";
}

TEST_F(ModelReloadTest, AWithdrawnModelIsNotFoundAndItsSessionsGoOn) {
  Deploy("default_hfcrbm.smm", "withdrawn.smm");
  ASSERT_NO_FATAL_FAILURE(StartServer());
  v1::SessionRequest open = OpenRequest("march", v1::PACING_AS_FAST_AS_READ);
  open.mutable_open()->set_model_id("withdrawn");
  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(open));
  ASSERT_EQ(ReadFrames(call, 5).size(), 5u);
  const std::weak_ptr<const StyleModel> withdrawn = Hosted("withdrawn");

  fs::remove(dir_ / "withdrawn.smm");
  absl::StatusOr<ModelLoadSummary> summary = server_->ReloadModels();
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->removed, std::vector<std::string>{"withdrawn"});
  EXPECT_EQ(summary->unchanged, std::vector<std::string>{"default_hfcrbm"});
  EXPECT_EQ(ListedIds(), std::vector<std::string>{"default_hfcrbm"});

  // New requests for it: NOT_FOUND, naming what there is.
  const grpc::Status described = Describe("withdrawn");
  EXPECT_EQ(described.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(absl::StrContains(described.error_message(), "default_hfcrbm"))
      << described.error_message();
  {
    SessionCall refused(channel_);
    ASSERT_TRUE(refused.Write(open));
    const grpc::Status status = refused.Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND)
        << status.error_message();
  }
  {
    auto stub = v1::AnimationService::NewStub(channel_);
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
    v1::BakeRequest bake;
    bake.set_model_id("withdrawn");
    *bake.add_schedule()->add_style() = testing::Weight("march", 1);
    bake.set_duration_seconds(1);
    v1::BakeResponse response;
    const grpc::Status status = stub->Bake(&context, bake, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND)
        << status.error_message();
  }

  // The session on it streams on until it closes; then the model is freed.
  ASSERT_EQ(ReadFrames(call, 5).size(), 5u);
  EXPECT_FALSE(withdrawn.expired());
  call.Cancel();
  call.Finish();
  EXPECT_TRUE(WaitFor([&] { return withdrawn.expired(); }))
      << withdrawn.use_count() << " owners left";
}

TEST_F(ModelReloadTest, AFailedReloadKeepsTheModelsAndIsCounted) {
  ASSERT_NO_FATAL_FAILURE(StartServer("127.0.0.1:0"));
  const std::weak_ptr<const StyleModel> model = Hosted("default_hfcrbm");
  fs::remove(dir_ / "default_hfcrbm.smm");
  std::ofstream(dir_ / "broken.smm") << "not a model";
  absl::StatusOr<ModelLoadSummary> summary = server_->ReloadModels();
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(absl::StrContains(summary.status().message(),
                                "holds no loadable *.smm model file"))
      << summary.status();
  EXPECT_EQ(ListedIds(), std::vector<std::string>{"default_hfcrbm"});
  EXPECT_EQ(Hosted("default_hfcrbm").lock(), model.lock());

  Deploy("default_hfcrbm.smm", "default_hfcrbm.smm");
  ASSERT_TRUE(server_->ReloadModels().ok());
  httplib::Client client("127.0.0.1", server_->metrics_port());
  httplib::Result result = client.Get("/metrics");
  ASSERT_TRUE(result) << httplib::to_string(result.error());
  for (const char* line : {"stylemotion_models_hosted 1\n",
                           "stylemotion_model_reloads_ok_total 1\n",
                           "stylemotion_model_reloads_failed_total 1\n"}) {
    EXPECT_TRUE(absl::StrContains(result->body, line)) << line;
  }
}

TEST_F(ModelReloadTest, CallsDuringRepeatedReloadsGetAModelOrNotFound) {
  ASSERT_NO_FATAL_FAILURE(StartServer());
  // A client that keeps listing, describing and streaming a model that comes
  // and goes, while the directory is reloaded twenty times.
  std::atomic<bool> stop{false};
  std::vector<std::string> unexpected;
  int calls = 0;
  std::thread client([&] {
    auto stub = v1::AnimationService::NewStub(channel_);
    v1::SessionRequest open =
        OpenRequest("march", v1::PACING_AS_FAST_AS_READ, /*frame_limit=*/3);
    open.mutable_open()->set_model_id("flip");
    while (!stop.load()) {
      ListedIds();
      const grpc::Status described = Describe("flip");
      SessionCall call(channel_);
      call.Write(open);
      const grpc::Status streamed = call.Finish();
      for (const grpc::Status& status : {described, streamed}) {
        if (!status.ok() && status.error_code() != grpc::StatusCode::NOT_FOUND)
          unexpected.push_back(status.error_message());
      }
      ++calls;
    }
  });
  for (int i = 0; i < 20; ++i) {
    if (i % 2 == 0) {
      Deploy("default_hfcrbm.smm", "flip.smm");
    } else {
      fs::remove(dir_ / "flip.smm");
    }
    EXPECT_TRUE(server_->ReloadModels().ok());
    absl::SleepFor(absl::Milliseconds(30));
  }
  stop = true;
  client.join();
  EXPECT_GT(calls, 0);
  EXPECT_TRUE(unexpected.empty()) << unexpected.front();
  EXPECT_TRUE(
      WaitFor([&] { return server_->service().active_sessions() == 0; }));
}

TEST(ModelReload, AServerWithoutAModelsDirCannotReload) {
  std::unique_ptr<AnimationServer> server = testing::StartServer();
  ASSERT_NE(server, nullptr);
  absl::StatusOr<ModelLoadSummary> summary = server->ReloadModels();
  ASSERT_FALSE(summary.ok());
  EXPECT_EQ(summary.status().code(), absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace stylemotion::server
