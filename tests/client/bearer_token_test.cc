// A server with --auth_tokens_file through the client library, the CLI and the
// load tester: without the token every call is UNAUTHENTICATED; with it
// (ClientOptions::bearer_token, --auth_token_file, $STYLEMOTION_AUTH_TOKEN)
// models list, sessions stream and a load test runs.
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/test_util.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

constexpr char kToken[] = "studio-token-0123456789";

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

class BearerTokenTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string tokens =
        WriteFile("bearer_tokens.txt", absl::StrCat("studio ", kToken, "\n"));
    server_ = testing::ServerProcess::Start(
        {absl::StrCat("--auth_tokens_file=", tokens)});
    ASSERT_NE(server_, nullptr);
  }
  std::unique_ptr<testing::ServerProcess> server_;
};

TEST_F(BearerTokenTest, TheLibrarySendsItsTokenOnEveryCall) {
  StyleMotionClient anonymous(server_->address());
  EXPECT_EQ(anonymous.ListModels().status().code(),
            absl::StatusCode::kUnauthenticated);
  ClientOptions options;
  options.bearer_token = kToken;
  StyleMotionClient client(server_->address(), options);
  ASSERT_TRUE(client.ListModels().ok());
  LiveSession::Options session_options;
  session_options.model_id = "default_hfcrbm";
  session_options.style = {{"march", 1.0f}};
  session_options.pacing = v1::PACING_AS_FAST_AS_READ;
  session_options.frame_limit = 5;
  session_options.gibbs_iterations = 10;
  auto session = client.OpenSession(session_options);
  ASSERT_TRUE(session.ok()) << session.status();
  v1::Frame frame;
  int frames = 0;
  while (!(*session)->finished()) {
    if ((*session)->NextFrame(&frame, absl::Milliseconds(200))) ++frames;
  }
  EXPECT_TRUE((*session)->Await().ok());
  EXPECT_EQ(frames, 5);
}

TEST_F(BearerTokenTest, TheToolsTakeATokenFileOrTheEnvironment) {
  const std::string server = absl::StrCat("--server=", server_->address());
  testing::CommandResult refused =
      testing::RunCommand({STYLEMOTION_CLI_PATH, "models", server});
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_THAT(refused.err, HasSubstr("UNAUTHENTICATED"));
  const std::string token_file =
      WriteFile("studio_token.txt", absl::StrCat(kToken, "\n"));
  testing::CommandResult listed =
      testing::RunCommand({STYLEMOTION_CLI_PATH, "models", server,
                           absl::StrCat("--auth_token_file=", token_file)});
  EXPECT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_THAT(listed.out, HasSubstr("default_hfcrbm"));
  setenv("STYLEMOTION_AUTH_TOKEN", kToken, 1);
  testing::CommandResult loaded = testing::RunCommand(
      {STYLEMOTION_LOADTEST_PATH, server, "--sessions=1",
       "--duration_seconds=1", "--ramp_seconds=0", "--gibbs=10", "--json"});
  unsetenv("STYLEMOTION_AUTH_TOKEN");
  EXPECT_EQ(loaded.exit_code, 0) << loaded.err;
  EXPECT_THAT(loaded.out, HasSubstr("\"error_count\":0"));
}

}  // namespace
}  // namespace stylemotion::client
