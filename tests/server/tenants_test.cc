// Tenants: bearer tokens on every RPC (the health check aside), a tenant's
// session bound, a reload of the tokens file, and /metrics behind a token.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <utility>

#include "absl/strings/match.h"
#include "gtest/gtest.h"
#include "server/server.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

using testing::Connect;
using testing::OpenRequest;
using testing::SessionCall;
using testing::StartServer;

// GET /metrics on loopback with an optional Authorization header; the HTTP
// status code (-1 when there is no answer).
int ScrapeStatus(int port, const std::string& authorization) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr = {};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return -1;
  }
  std::string request = "GET /metrics HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  if (!authorization.empty()) {
    request += "Authorization: " + authorization + "\r\n";
  }
  request += "Connection: close\r\n\r\n";
  send(fd, request.data(), request.size(), 0);
  char reply[64] = {};
  const ssize_t n = recv(fd, reply, sizeof(reply) - 1, MSG_WAITALL);
  close(fd);
  int status = -1;
  if (n > 12) std::sscanf(reply, "HTTP/1.1 %d", &status);
  return status;
}

constexpr char kAlice[] = "alice-token-0123456789";
constexpr char kBob[] = "bob-token-0123456789ab";
constexpr char kAliceNext[] = "alice-token-next-98765";

std::string WriteTokens(const std::string& text) {
  const std::string path = ::testing::TempDir() + "/tenant_tokens.txt";
  std::ofstream(path) << text;
  return path;
}

grpc::Status ListModels(int port, const std::string& bearer) {
  auto stub = v1::AnimationService::NewStub(Connect(port));
  grpc::ClientContext context;
  if (!bearer.empty()) context.AddMetadata("authorization", "Bearer " + bearer);
  v1::ListModelsResponse response;
  return stub->ListModels(&context, {}, &response);
}

// Opens a real-time session; its first response's status (OK once started).
grpc::Status OpenAs(SessionCall& call) {
  if (!call.Write(OpenRequest("march", v1::PACING_REAL_TIME))) {
    return call.Finish();
  }
  v1::SessionResponse response;
  if (call.Read(&response) && response.has_started()) return grpc::Status::OK;
  return call.Finish();
}

TEST(Tenants, BearerTokensNameTheTenantAndBoundItsSessions) {
  ServerOptions options;
  options.auth_tokens_file = WriteTokens(
      absl::StrCat("# tenant token\nalice ", kAlice, "\nbob ", kBob, "\n"));
  options.max_sessions_per_tenant = 1;
  options.metrics_address = "127.0.0.1:0";
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  const int port = server->port();

  EXPECT_EQ(ListModels(port, "").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  const grpc::Status wrong = ListModels(port, "not-a-token-at-all-xx");
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(absl::StrContains(wrong.error_message(), "not known"));
  EXPECT_TRUE(ListModels(port, kAlice).ok());

  auto channel = Connect(port);
  SessionCall anonymous(channel);
  EXPECT_EQ(OpenAs(anonymous).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  SessionCall alice(channel, absl::Seconds(20), kAlice);
  ASSERT_TRUE(OpenAs(alice).ok());
  SessionCall alice_again(channel, absl::Seconds(20), kAlice);
  const grpc::Status refused = OpenAs(alice_again);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StrContains(refused.error_message(),
                                "tenant 'alice' has 1 Session streams open"))
      << refused.error_message();
  SessionCall bob(channel, absl::Seconds(20), kBob);
  EXPECT_TRUE(OpenAs(bob).ok());

  // Sessions and frames are counted by tenant and model (just after the
  // session's start is sent).
  const std::pair<std::string, std::string> alice_hfcrbm = {"alice",
                                                            "default_hfcrbm"};
  const std::pair<std::string, std::string> bob_hfcrbm = {"bob",
                                                          "default_hfcrbm"};
  EXPECT_TRUE(testing::WaitFor(
      [&] {
        const TenantModelStats counts =
            server->service().stats().by_tenant_model;
        return counts.count(alice_hfcrbm) == 1 &&
               counts.count(bob_hfcrbm) == 1 &&
               counts.at(alice_hfcrbm).active == 1 &&
               counts.at(bob_hfcrbm).admitted == 1;
      },
      absl::Seconds(5)));

  // /metrics wants a token too.
  EXPECT_EQ(ScrapeStatus(server->metrics_port(), ""), 401);
  EXPECT_EQ(ScrapeStatus(server->metrics_port(), absl::StrCat("Bearer ", kBob)),
            200);

  // A reload replaces the tokens; a broken file keeps them.
  WriteTokens(absl::StrCat("alice ", kAliceNext, "\n"));
  ASSERT_EQ(server->ReloadTokens().value_or(0), 1);
  EXPECT_EQ(ListModels(port, kAlice).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(ListModels(port, kAliceNext).ok());
  WriteTokens("alice short\n");
  const absl::StatusOr<int> broken = server->ReloadTokens();
  EXPECT_EQ(broken.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(broken.status().message(), "line 1"));
  EXPECT_TRUE(ListModels(port, kAliceNext).ok());
}

// --max_bakes_per_tenant bounds one tenant's bakes, running or waiting; the
// slot is free again when its bake ends.
TEST(Tenants, BakesAreBoundedPerTenant) {
  ServerOptions options;
  options.auth_tokens_file =
      WriteTokens(absl::StrCat("alice ", kAlice, "\nbob ", kBob, "\n"));
  options.max_bakes_per_tenant = 1;
  options.worker_threads = 2;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = v1::AnimationService::NewStub(Connect(server->port()));
  v1::BakeRequest slow;  // minutes of work: cancelled below
  slow.set_model_id("default_hfcrbm");
  *slow.add_schedule()->add_style() = testing::Weight("march", 1);
  slow.set_duration_seconds(20);
  slow.set_gibbs_iterations(10000);
  v1::BakeRequest quick = slow;
  quick.set_duration_seconds(0.3);
  quick.set_gibbs_iterations(5);
  auto bake = [&](const v1::BakeRequest& request, const char* token,
                  grpc::ClientContext* context) {
    context->AddMetadata("authorization", absl::StrCat("Bearer ", token));
    context->set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
    v1::BakeResponse response;
    return stub->Bake(context, request, &response);
  };
  grpc::ClientContext slow_context;
  grpc::Status slow_status;
  std::thread slow_bake(
      [&] { slow_status = bake(slow, kAlice, &slow_context); });
  absl::SleepFor(absl::Milliseconds(500));  // it is running
  grpc::ClientContext second;
  const grpc::Status refused = bake(quick, kAlice, &second);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StrContains(refused.error_message(),
                                "tenant 'alice' has 1 bakes running"))
      << refused.error_message();
  grpc::ClientContext bobs;
  EXPECT_TRUE(bake(quick, kBob, &bobs).ok());
  slow_context.TryCancel();
  slow_bake.join();
  EXPECT_EQ(slow_status.error_code(), grpc::StatusCode::CANCELLED);
  // The worker notices the cancel within a frame; then alice may bake again.
  grpc::Status again;
  for (int i = 0; i < 50; ++i) {
    grpc::ClientContext context;
    again = bake(quick, kAlice, &context);
    if (again.ok()) break;
    absl::SleepFor(absl::Milliseconds(100));
  }
  EXPECT_TRUE(again.ok()) << again.error_message();
}

// Listening beyond loopback needs tokens or mutual TLS, or an explicit flag.
TEST(Tenants, AnUnauthenticatedListenBeyondLoopbackNeedsAFlag) {
  ServerOptions options;
  options.address = "0.0.0.0:0";
  const absl::Status refused = Validate(options);
  EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(refused.message(), "--allow_unauthenticated"))
      << refused;
  options.allow_unauthenticated = true;
  EXPECT_TRUE(Validate(options).ok());
  options.allow_unauthenticated = false;
  options.auth_tokens_file = "tokens.txt";
  EXPECT_TRUE(Validate(options).ok());
  options.address = "127.0.0.1:0";
  options.auth_tokens_file.clear();
  EXPECT_TRUE(Validate(options).ok());
}

}  // namespace
}  // namespace stylemotion::server
