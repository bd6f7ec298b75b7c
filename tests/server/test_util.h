// Shared helpers for server tests: where the models are, an in-process server
// on a loopback port, and a blocking session client with bounded waits.
#ifndef STYLEMOTION_TESTS_SERVER_TEST_UTIL_H_
#define STYLEMOTION_TESTS_SERVER_TEST_UTIL_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "gtest/gtest.h"
#include "server/model_registry.h"
#include "server/server.h"
#include "stylemotion/v1/animation.grpc.pb.h"

namespace stylemotion::server::testing {

namespace v1 = ::stylemotion::v1;

// $STYLEMOTION_MODELS_DIR, else ${STYLEMOTION_SOURCE_DIR}/models/trained (set
// by ctest). A test without either fails rather than skips.
inline std::string ModelsDir() {
  if (const char* dir = std::getenv("STYLEMOTION_MODELS_DIR");
      dir != nullptr && *dir) {
    return dir;
  }
  const char* source = std::getenv("STYLEMOTION_SOURCE_DIR");
  EXPECT_NE(source, nullptr)
      << "STYLEMOTION_SOURCE_DIR is not set (run through ctest)";
  return source == nullptr ? std::string()
                           : std::string(source) + "/models/trained";
}

// An empty directory of the running test's own, under the working directory
// (ctest runs each test binary in its own folder of the build tree, so two
// build trees testing at once do not share it, as they would share /tmp).
inline std::string FreshTestDir() {
  const std::filesystem::path dir =
      std::filesystem::current_path() / "scratch" /
      ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

inline std::unique_ptr<ModelRegistry> LoadModels() {
  absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
      ModelRegistry::LoadDirectory(ModelsDir());
  EXPECT_TRUE(registry.ok()) << registry.status();
  return registry.ok() ? *std::move(registry) : nullptr;
}

// An in-process server on 127.0.0.1:<free port>.
inline std::unique_ptr<AnimationServer> StartServer(
    ServerOptions options = {}) {
  options.address = "127.0.0.1:0";
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  if (registry == nullptr) return nullptr;
  absl::StatusOr<std::unique_ptr<AnimationServer>> server =
      AnimationServer::Start(options, std::move(registry));
  EXPECT_TRUE(server.ok()) << server.status();
  return server.ok() ? *std::move(server) : nullptr;
}

inline std::shared_ptr<grpc::Channel> Connect(
    int port, const grpc::ChannelArguments& args = {}) {
  return grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", port),
                                   grpc::InsecureChannelCredentials(), args);
}

// Waits up to `timeout` for `done`, polling every 10 ms.
inline bool WaitFor(const std::function<bool()>& done,
                    absl::Duration timeout = absl::Seconds(5)) {
  const absl::Time deadline = absl::Now() + timeout;
  while (absl::Now() < deadline) {
    if (done()) return true;
    absl::SleepFor(absl::Milliseconds(10));
  }
  return done();
}

inline v1::StyleWeight Weight(const std::string& style, float weight) {
  v1::StyleWeight w;
  w.set_style(style);
  w.set_weight(weight);
  return w;
}

// An open request for the HFCRBM default with cheap generation.
inline v1::SessionRequest OpenRequest(
    const std::string& style = "march",
    v1::Pacing pacing = v1::PACING_AS_FAST_AS_READ, uint64_t frame_limit = 0,
    uint64_t rng_seed = 7) {
  v1::SessionRequest request;
  v1::OpenSession* open = request.mutable_open();
  open->set_model_id("default_hfcrbm");
  *open->add_style() = Weight(style, 1);
  open->set_pacing(pacing);
  open->set_frame_limit(frame_limit);
  open->mutable_rng_seed()->set_value(rng_seed);
  open->set_gibbs_iterations(10);
  return request;
}

inline v1::SessionRequest StyleRequest(const std::string& style,
                                       float transition = 0) {
  v1::SessionRequest request;
  *request.mutable_style()->add_style() = Weight(style, 1);
  request.mutable_style()->set_transition_seconds(transition);
  return request;
}

// A style update timed to apply from frame `at_frame`.
inline v1::SessionRequest TimedStyleRequest(const std::string& style,
                                            uint64_t at_frame,
                                            float transition = 0) {
  v1::SessionRequest request = StyleRequest(style, transition);
  request.mutable_style()->set_at_frame(at_frame);
  return request;
}

inline v1::SessionRequest ControlRequest(v1::Control::Action action) {
  v1::SessionRequest request;
  request.mutable_control()->set_action(action);
  return request;
}

// A blocking Session call whose every wait is bounded by the call deadline.
class SessionCall {
 public:
  // `bearer`: a token sent as "authorization: Bearer TOKEN" (none if empty).
  SessionCall(const std::shared_ptr<grpc::Channel>& channel,
              absl::Duration deadline = absl::Seconds(20),
              const std::string& bearer = "")
      : stub_(v1::AnimationService::NewStub(channel)) {
    context_.set_deadline(absl::ToChronoTime(absl::Now() + deadline));
    if (!bearer.empty())
      context_.AddMetadata("authorization", "Bearer " + bearer);
    stream_ = stub_->Session(&context_);
  }
  ~SessionCall() {
    if (!finished_) {
      context_.TryCancel();
      Finish();
    }
  }

  bool Write(const v1::SessionRequest& request) {
    return stream_->Write(request);
  }
  bool WritesDone() { return stream_->WritesDone(); }
  bool Read(v1::SessionResponse* response) { return stream_->Read(response); }
  // Reads until the next frame (events go to `events`); false at the stream's
  // end.
  bool ReadFrame(v1::Frame* frame,
                 std::vector<v1::SessionEvent>* events = nullptr) {
    v1::SessionResponse response;
    while (stream_->Read(&response)) {
      if (response.has_frame()) {
        *frame = response.frame();
        return true;
      }
      if (response.has_started()) started_ = response.started();
      if (response.has_event() && events != nullptr)
        events->push_back(response.event());
    }
    return false;
  }
  // Reads everything left, then returns the call's status.
  grpc::Status Finish(std::vector<v1::SessionResponse>* rest = nullptr) {
    v1::SessionResponse response;
    while (stream_->Read(&response)) {
      if (rest != nullptr) rest->push_back(response);
    }
    finished_ = true;
    return stream_->Finish();
  }
  void Cancel() { context_.TryCancel(); }
  // After Finish: the server's trailing metadata.
  const grpc::ClientContext& context() const { return context_; }
  const v1::SessionStarted& started() const { return started_; }

 private:
  std::unique_ptr<v1::AnimationService::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<
      grpc::ClientReaderWriter<v1::SessionRequest, v1::SessionResponse>>
      stream_;
  v1::SessionStarted started_;
  bool finished_ = false;
};

}  // namespace stylemotion::server::testing

#endif  // STYLEMOTION_TESTS_SERVER_TEST_UTIL_H_
