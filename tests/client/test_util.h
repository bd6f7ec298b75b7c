// Helpers for the client integration tests: the real stylemotion-server binary
// on a free loopback port (killed in teardown), subprocess runs of the CLI with
// bounded waits, and where the models are.
#ifndef STYLEMOTION_TESTS_CLIENT_TEST_UTIL_H_
#define STYLEMOTION_TESTS_CLIENT_TEST_UTIL_H_

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "client/client.h"
#include "gtest/gtest.h"

namespace stylemotion::testing {

// STYLEMOTION_MODELS_DIR, else ${STYLEMOTION_SOURCE_DIR}/models/trained.
inline std::string ModelsDir() {
  if (const char* dir = std::getenv("STYLEMOTION_MODELS_DIR"); dir && *dir)
    return dir;
  const char* source = std::getenv("STYLEMOTION_SOURCE_DIR");
  EXPECT_NE(source, nullptr)
      << "STYLEMOTION_SOURCE_DIR is not set (run through ctest)";
  return absl::StrCat(source ? source : ".", "/models/trained");
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// A port that was free a moment ago (the kernel picks it).
inline int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr = {};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  close(fd);
  return port;
}

// Forks and execs argv[0] with stdout and stderr redirected to files.
inline pid_t Spawn(const std::vector<std::string>& args,
                   const std::string& stdout_path,
                   const std::string& stderr_path) {
  std::vector<char*> argv;
  for (const std::string& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int out =
        open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err =
        open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out >= 0) dup2(out, 1);
    if (err >= 0) dup2(err, 2);
    const int null_in = open("/dev/null", O_RDONLY);
    if (null_in >= 0) dup2(null_in, 0);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Waits up to `timeout` for `pid`; kills it (SIGKILL) after that. Returns the
// exit code, 128 + signal when killed by a signal, -1 on timeout.
inline int WaitFor(pid_t pid, absl::Duration timeout) {
  const absl::Time deadline = absl::Now() + timeout;
  int status = 0;
  while (true) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0) return -1;
    if (absl::Now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    absl::SleepFor(absl::Milliseconds(20));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs a command to completion (bounded), capturing its output.
inline CommandResult RunCommand(const std::vector<std::string>& args,
                                absl::Duration timeout = absl::Seconds(120)) {
  static int counter = 0;
  const std::string base = absl::StrCat("command_", getpid(), "_", counter++);
  const pid_t pid = Spawn(args, base + ".out", base + ".err");
  CommandResult result;
  result.exit_code = WaitFor(pid, timeout);
  result.out = ReadFile(base + ".out");
  result.err = ReadFile(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return result;
}

// The real server binary on 127.0.0.1:<free port>, stopped with SIGTERM (then
// SIGKILL) when destroyed. Its log goes to server_<port>.log in the working
// directory.
class ServerProcess {
 public:
  static std::unique_ptr<ServerProcess> Start(
      const std::vector<std::string>& extra_flags = {}) {
    auto server = std::unique_ptr<ServerProcess>(new ServerProcess);
    for (int attempt = 0; attempt < 3; ++attempt) {
      const int port = FreePort();
      server->address_ = absl::StrCat("127.0.0.1:", port);
      server->log_path_ = absl::StrCat("server_", port, ".log");
      std::vector<std::string> args = {
          STYLEMOTION_SERVER_PATH, absl::StrCat("--address=", server->address_),
          absl::StrCat("--models_dir=", ModelsDir()),
          // A short drain at the test's end (Stop); tests of the drain pass
          // their own.
          "--drain_seconds=0.5"};
      args.insert(args.end(), extra_flags.begin(), extra_flags.end());
      server->pid_ = Spawn(args, server->log_path_, server->log_path_ + ".err");
      if (server->WaitUntilReady(absl::Seconds(60))) return server;
      server->Stop();
    }
    ADD_FAILURE() << "stylemotion-server did not become ready; log:\n"
                  << ReadFile(server->log_path_ + ".err");
    return nullptr;
  }

  ~ServerProcess() { Stop(); }

  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  std::string log() const { return ReadFile(log_path_ + ".err"); }

  // SIGTERM, then SIGKILL after 10 s; returns the exit code (-1 if killed).
  int Stop() {
    if (pid_ <= 0) return exit_code_;
    kill(pid_, SIGTERM);
    exit_code_ = WaitFor(pid_, absl::Seconds(10));
    pid_ = -1;
    return exit_code_;
  }

 private:
  ServerProcess() = default;

  bool WaitUntilReady(absl::Duration timeout) {
    client::ClientOptions options;
    options.rpc_timeout = absl::Milliseconds(500);
    client::StyleMotionClient client(address_, options);
    const absl::Time deadline = absl::Now() + timeout;
    while (absl::Now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {  // exited (port taken?)
        pid_ = -1;
        return false;
      }
      // Answering at all is ready; a server with tokens says UNAUTHENTICATED.
      const absl::StatusCode code = client.ListModels().status().code();
      if (code == absl::StatusCode::kOk ||
          code == absl::StatusCode::kUnauthenticated) {
        return true;
      }
      absl::SleepFor(absl::Milliseconds(100));
    }
    return false;
  }

  std::string address_;
  std::string log_path_;
  pid_t pid_ = -1;
  int exit_code_ = -1;
};

// One real server per test suite and a client of it per test.
class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = ServerProcess::Start().release(); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(server_, nullptr) << "no server";
    client_ = std::make_unique<client::StyleMotionClient>(server_->address());
  }
  static inline ServerProcess* server_ = nullptr;
  std::unique_ptr<client::StyleMotionClient> client_;
};

}  // namespace stylemotion::testing

#endif  // STYLEMOTION_TESTS_CLIENT_TEST_UTIL_H_
