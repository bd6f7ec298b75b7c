// The stylemotion-server binary: starts on a free port, answers health checks,
// on SIGTERM ends open streams with UNAVAILABLE and exits 0 within a bound, and
// on SIGHUP loads its models directory again.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "protos/health.grpc.pb.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

using testing::Connect;
using testing::OpenRequest;
using testing::SessionCall;

// A child process running the server binary, stdout on a pipe and, when
// `stderr_path` is given, its log in that file.
class ServerProcess {
 public:
  explicit ServerProcess(const std::vector<std::string>& flags,
                         const std::string& stderr_path = "") {
    int out[2];
    EXPECT_EQ(pipe(out), 0);
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      if (!stderr_path.empty()) {
        const int log =
            open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (log >= 0) dup2(log, STDERR_FILENO);
      }
      std::vector<std::string> args = {STYLEMOTION_SERVER_BINARY};
      args.insert(args.end(), flags.begin(), flags.end());
      std::vector<char*> argv;
      for (std::string& arg : args) argv.push_back(arg.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(out[1]);
    stdout_ = out[0];
  }
  ~ServerProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (stdout_ >= 0) close(stdout_);
  }

  // The port from the "listening on port N" line, or 0 after `timeout`.
  int WaitForPort(absl::Duration timeout) {
    const absl::Time deadline = absl::Now() + timeout;
    std::string text;
    while (absl::Now() < deadline) {
      pollfd fd{stdout_, POLLIN, 0};
      const int ms =
          static_cast<int>(absl::ToInt64Milliseconds(deadline - absl::Now()));
      if (poll(&fd, 1, std::max(ms, 1)) <= 0) continue;
      char buffer[256];
      const ssize_t n = read(stdout_, buffer, sizeof(buffer));
      if (n <= 0) return 0;
      text.append(buffer, static_cast<size_t>(n));
      const size_t at = text.find("listening on port ");
      const size_t end = at == std::string::npos ? at : text.find('\n', at);
      if (end != std::string::npos) {
        int port = 0;
        const size_t start = at + std::strlen("listening on port ");
        if (absl::SimpleAtoi(text.substr(start, end - start), &port))
          return port;
        return 0;
      }
    }
    return 0;
  }

  // The exit code, or -1 if it did not exit within `timeout`.
  int WaitForExit(absl::Duration timeout) {
    const absl::Time deadline = absl::Now() + timeout;
    while (absl::Now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      absl::SleepFor(absl::Milliseconds(10));
    }
    return -1;
  }

  void Signal(int signal) { kill(pid_, signal); }

 private:
  pid_t pid_ = -1;
  int stdout_ = -1;
  bool exited_ = false;
};

grpc::health::v1::HealthCheckResponse::ServingStatus Health(
    const std::shared_ptr<grpc::Channel>& channel) {
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
  grpc::health::v1::HealthCheckResponse response;
  EXPECT_TRUE(stub->Check(&context, {}, &response).ok());
  return response.status();
}

// SIGTERM drains: health goes NOT_SERVING and new sessions are refused at
// once, while the open session keeps streaming for --drain_seconds (told so by
// a KIND_DRAINING event); then it ends with UNAVAILABLE saying how to resume,
// and the server exits 0.
TEST(ServerMain, ServesHealthAndDrainsOnSigterm) {
  ServerProcess process({"--address=127.0.0.1:0",
                         absl::StrCat("--models_dir=", testing::ModelsDir()),
                         "--drain_seconds=1.5", "--shutdown_grace_seconds=3"});
  const int port = process.WaitForPort(absl::Seconds(20));
  ASSERT_GT(port, 0);
  auto channel = Connect(port);
  EXPECT_EQ(Health(channel), grpc::health::v1::HealthCheckResponse::SERVING);
  SessionCall call(channel);
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  v1::Frame frame;
  ASSERT_TRUE(call.ReadFrame(&frame));

  const absl::Time start = absl::Now();
  process.Signal(SIGTERM);
  absl::SleepFor(absl::Milliseconds(300));
  EXPECT_EQ(Health(channel),
            grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  SessionCall refused(channel);
  ASSERT_TRUE(refused.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  const grpc::Status refusal = refused.Finish();
  EXPECT_EQ(refusal.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(absl::StrContains(refusal.error_message(), "draining"))
      << refusal.error_message();
  // The open session streams on through the drain, told how long it has.
  int frames_in_drain = 0;
  std::vector<v1::SessionEvent> events;
  while (absl::Now() - start < absl::Seconds(1) &&
         call.ReadFrame(&frame, &events)) {
    ++frames_in_drain;
  }
  EXPECT_GE(frames_in_drain, 15);  // about 0.7 s at 30 fps
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind(), v1::SessionEvent::KIND_DRAINING);
  EXPECT_TRUE(absl::StrContains(events[0].message(), "within 1.5s"))
      << events[0].message();
  const grpc::Status status = call.Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(absl::StrContains(status.error_message(),
                                "open the session on another server"))
      << status.error_message();
  EXPECT_GE(absl::Now() - start, absl::Seconds(1.4));
  EXPECT_EQ(process.WaitForExit(absl::Seconds(8)), 0);
  EXPECT_LT(absl::Now() - start, absl::Seconds(8));
}

TEST(ServerMain, SigintAlsoExitsZero) {
  ServerProcess process({"--address=127.0.0.1:0",
                         absl::StrCat("--models_dir=", testing::ModelsDir())});
  ASSERT_GT(process.WaitForPort(absl::Seconds(20)), 0);
  process.Signal(SIGINT);
  EXPECT_EQ(process.WaitForExit(absl::Seconds(5)), 0);
}

TEST(ServerMain, InvalidFlagsAreRefused) {
  ServerProcess process({"--address=127.0.0.1:0",
                         absl::StrCat("--models_dir=", testing::ModelsDir()),
                         "--max_sessions=0"});
  EXPECT_EQ(process.WaitForExit(absl::Seconds(10)), 2);
  ServerProcess threads({"--address=127.0.0.1:0",
                         absl::StrCat("--models_dir=", testing::ModelsDir()),
                         "--generation_threads=0"});
  EXPECT_EQ(threads.WaitForExit(absl::Seconds(10)), 2);
  // Frames generated ahead must fit in the outbox with room to spare.
  ServerProcess lookahead({"--address=127.0.0.1:0",
                           absl::StrCat("--models_dir=", testing::ModelsDir()),
                           "--outbox_frames=4", "--lookahead_frames=4"});
  EXPECT_EQ(lookahead.WaitForExit(absl::Seconds(10)), 2);
  ServerProcess gibbs({"--address=127.0.0.1:0",
                       absl::StrCat("--models_dir=", testing::ModelsDir()),
                       "--max_session_gibbs_iterations=0"});
  EXPECT_EQ(gibbs.WaitForExit(absl::Seconds(10)), 2);
  for (const char* keepalive :
       {"--keepalive_seconds=0", "--keepalive_timeout_seconds=nan",
        "--min_client_ping_seconds=-1"}) {
    SCOPED_TRACE(keepalive);
    ServerProcess bad({"--address=127.0.0.1:0",
                       absl::StrCat("--models_dir=", testing::ModelsDir()),
                       keepalive});
    EXPECT_EQ(bad.WaitForExit(absl::Seconds(10)), 2);
  }
  // A TLS certificate without its key: refused before the models load.
  ServerProcess tls({"--address=127.0.0.1:0",
                     absl::StrCat("--models_dir=", testing::ModelsDir()),
                     "--tls_cert_file=server.pem"});
  EXPECT_EQ(tls.WaitForExit(absl::Seconds(10)), 2);
  // Valid flags, but a metrics address that is not host:port: it cannot start.
  ServerProcess metrics({"--address=127.0.0.1:0",
                         absl::StrCat("--models_dir=", testing::ModelsDir()),
                         "--metrics_address=nonsense"});
  EXPECT_EQ(metrics.WaitForExit(absl::Seconds(10)), 1);
}

// The ids ListModels returns, or none if the call fails.
std::vector<std::string> ListedIds(
    const std::shared_ptr<grpc::Channel>& channel) {
  auto stub = v1::AnimationService::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
  v1::ListModelsResponse response;
  std::vector<std::string> ids;
  if (!stub->ListModels(&context, {}, &response).ok()) return ids;
  for (const v1::ModelInfo& info : response.models()) ids.push_back(info.id());
  return ids;
}

TEST(ServerMain, SighupReloadsTheModelsDir) {
  namespace fs = std::filesystem;
  const fs::path dir = testing::FreshTestDir();
  const fs::path models = testing::ModelsDir();
  fs::copy_file(models / "default_fcrbm.smm", dir / "first.smm");
  const std::string log = (dir / "server.log").string();
  ServerProcess process(
      {"--address=127.0.0.1:0", absl::StrCat("--models_dir=", dir.string())},
      log);
  const auto logged = [&log](const std::string& text) {
    std::ifstream in(log);
    const std::string contents((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
    return absl::StrContains(contents, text);
  };
  const int port = process.WaitForPort(absl::Seconds(20));
  ASSERT_GT(port, 0);
  auto channel = Connect(port);
  EXPECT_EQ(ListedIds(channel), std::vector<std::string>{"first"});

  fs::copy_file(models / "default_fcrbm.smm", dir / "second.smm.partial");
  fs::rename(dir / "second.smm.partial", dir / "second.smm");
  process.Signal(SIGHUP);
  const std::vector<std::string> both = {"first", "second"};
  EXPECT_TRUE(testing::WaitFor([&] { return ListedIds(channel) == both; },
                               absl::Seconds(10)));
  // The log line comes just after the swap that ListModels sees.
  EXPECT_TRUE(testing::WaitFor([&] { return logged("SIGHUP: reloaded"); },
                               absl::Seconds(10)));

  // A reload that finds nothing loadable keeps serving what it had.
  fs::remove(dir / "first.smm");
  fs::remove(dir / "second.smm");
  process.Signal(SIGHUP);
  EXPECT_TRUE(testing::WaitFor(
      [&] { return logged("SIGHUP: reload failed, still serving"); },
      absl::Seconds(10)));
  EXPECT_EQ(ListedIds(channel), both);
  process.Signal(SIGTERM);
  EXPECT_EQ(process.WaitForExit(absl::Seconds(5)), 0);
  fs::remove_all(dir);
}

// One audit line at a session's start and one at its end, naming the client's
// own address (not the connection guard's socket pair).
TEST(ServerMain, AuditLinesNameTheClientsAddress) {
  namespace fs = std::filesystem;
  const fs::path dir = testing::FreshTestDir();
  const std::string log = (dir / "server.log").string();
  ServerProcess process({"--address=127.0.0.1:0",
                         absl::StrCat("--models_dir=", testing::ModelsDir())},
                        log);
  const int port = process.WaitForPort(absl::Seconds(20));
  ASSERT_GT(port, 0);
  {
    SessionCall call(Connect(port));
    v1::SessionRequest open = OpenRequest("march", v1::PACING_AS_FAST_AS_READ);
    open.mutable_open()->set_frame_limit(5);
    ASSERT_TRUE(call.Write(open));
    EXPECT_TRUE(call.Finish().ok());
  }
  const auto logged = [&log](const std::string& text) {
    std::ifstream in(log);
    const std::string contents((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
    return absl::StrContains(contents, text);
  };
  EXPECT_TRUE(testing::WaitFor([&] { return logged(" ended (frame limit"); },
                               absl::Seconds(10)));
  EXPECT_TRUE(logged(" opened: tenant= peer=ipv4:127.0.0.1:"));
  EXPECT_FALSE(logged("peer=fd:"));
  process.Signal(SIGTERM);
  EXPECT_EQ(process.WaitForExit(absl::Seconds(5)), 0);
  fs::remove_all(dir);
}

TEST(ServerMain, AMissingModelsDirIsFatal) {
  ServerProcess process(
      {"--address=127.0.0.1:0", "--models_dir=/nonexistent/models"});
  EXPECT_EQ(process.WaitForExit(absl::Seconds(10)), 1);
}

}  // namespace
}  // namespace stylemotion::server
