// Every server option is checked before anything starts: a bad value is
// INVALID_ARGUMENT naming its flag, the value and the rule; the edges of each
// range are accepted. An address that cannot be bound is UNAVAILABLE.
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "gtest/gtest.h"
#include "server/server.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

struct Case {
  std::string flag;  // the message must name --flag
  std::function<void(ServerOptions*)> edit;
};

TEST(ServerOptions, TheDefaultsAreValid) {
  EXPECT_TRUE(Validate(ServerOptions()).ok()) << Validate(ServerOptions());
}

TEST(ServerOptions, EveryOutOfRangeValueNamesItsFlag) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {"address", [](ServerOptions* o) { o->address = ""; }},
      {"max_sessions", [](ServerOptions* o) { o->max_sessions = 0; }},
      {"max_sessions", [](ServerOptions* o) { o->max_sessions = 100001; }},
      {"max_frames_per_session",
       [](ServerOptions* o) { o->max_frames_per_session = 0; }},
      {"idle_timeout_seconds",
       [](ServerOptions* o) { o->idle_timeout_seconds = 0; }},
      {"idle_timeout_seconds",
       [nan](ServerOptions* o) { o->idle_timeout_seconds = nan; }},
      {"idle_timeout_seconds",
       [inf](ServerOptions* o) { o->idle_timeout_seconds = inf; }},
      {"worker_threads", [](ServerOptions* o) { o->worker_threads = 0; }},
      {"worker_threads", [](ServerOptions* o) { o->worker_threads = 257; }},
      {"max_message_bytes",
       [](ServerOptions* o) { o->max_message_bytes = 4095; }},
      {"max_message_bytes",
       [](ServerOptions* o) { o->max_message_bytes = (int64_t{1} << 30) + 1; }},
      {"max_bake_seconds", [](ServerOptions* o) { o->max_bake_seconds = -1; }},
      {"max_bake_seconds",
       [nan](ServerOptions* o) { o->max_bake_seconds = nan; }},
      {"outbox_frames", [](ServerOptions* o) { o->outbox_frames = 0; }},
      {"outbox_frames", [](ServerOptions* o) { o->outbox_frames = 1025; }},
      {"generation_threads",
       [](ServerOptions* o) { o->generation_threads = 0; }},
      {"generation_threads",
       [](ServerOptions* o) { o->generation_threads = 257; }},
      {"max_session_gibbs_iterations",
       [](ServerOptions* o) { o->max_session_gibbs_iterations = 0; }},
      {"max_session_gibbs_iterations",
       [](ServerOptions* o) { o->max_session_gibbs_iterations = 10001; }},
      {"keepalive_seconds",
       [](ServerOptions* o) { o->keepalive_seconds = 0.09; }},
      {"keepalive_seconds",
       [nan](ServerOptions* o) { o->keepalive_seconds = nan; }},
      {"keepalive_timeout_seconds",
       [](ServerOptions* o) { o->keepalive_timeout_seconds = 86401; }},
      {"min_client_ping_seconds",
       [inf](ServerOptions* o) { o->min_client_ping_seconds = inf; }},
      {"lookahead_frames", [](ServerOptions* o) { o->lookahead_frames = -1; }},
      {"lookahead_frames", [](ServerOptions* o) { o->lookahead_frames = 31; }},
      {"max_streams", [](ServerOptions* o) { o->max_streams = 0; }},
      {"open_timeout_seconds",
       [nan](ServerOptions* o) { o->open_timeout_seconds = nan; }},
      {"max_streams_per_connection",
       [](ServerOptions* o) { o->max_streams_per_connection = 0; }},
      {"memory_quota_mb", [](ServerOptions* o) { o->memory_quota_mb = 8; }},
      // Frames made ahead must leave the slow reader room in the outbox.
      {"lookahead_frames",
       [](ServerOptions* o) {
         o->outbox_frames = 4;
         o->lookahead_frames = 4;
       }},
  };
  for (const Case& c : cases) {
    ServerOptions options;
    c.edit(&options);
    const absl::Status status = Validate(options);
    SCOPED_TRACE(c.flag);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_TRUE(absl::StrContains(status.message(), "--" + c.flag)) << status;
  }
}

TEST(ServerOptions, TheEdgesOfEachRangeAreAccepted) {
  const std::vector<Case> cases = {
      {"max_sessions", [](ServerOptions* o) { o->max_sessions = 1; }},
      {"max_sessions", [](ServerOptions* o) { o->max_sessions = 100000; }},
      {"max_frames_per_session",
       [](ServerOptions* o) { o->max_frames_per_session = 1; }},
      {"worker_threads", [](ServerOptions* o) { o->worker_threads = 256; }},
      {"max_message_bytes",
       [](ServerOptions* o) { o->max_message_bytes = 4096; }},
      {"max_message_bytes",
       [](ServerOptions* o) { o->max_message_bytes = int64_t{1} << 30; }},
      {"generation_threads",
       [](ServerOptions* o) { o->generation_threads = 256; }},
      {"max_session_gibbs_iterations",
       [](ServerOptions* o) { o->max_session_gibbs_iterations = 10000; }},
      {"keepalive_seconds",
       [](ServerOptions* o) { o->keepalive_seconds = 0.1; }},
      {"keepalive_timeout_seconds",
       [](ServerOptions* o) { o->keepalive_timeout_seconds = 86400; }},
      {"lookahead_frames",
       [](ServerOptions* o) {
         o->outbox_frames = 1;
         o->lookahead_frames = 0;
       }},
      {"lookahead_frames",
       [](ServerOptions* o) {
         o->outbox_frames = 31;
         o->lookahead_frames = 30;
       }},
  };
  for (const Case& c : cases) {
    ServerOptions options;
    c.edit(&options);
    SCOPED_TRACE(c.flag);
    EXPECT_TRUE(Validate(options).ok()) << Validate(options);
  }
}

TEST(ServerOptions, AnAddressInUseIsUnavailable) {
  std::unique_ptr<AnimationServer> first = testing::StartServer();
  ASSERT_NE(first, nullptr);
  ServerOptions options;
  options.address = absl::StrCat("127.0.0.1:", first->port());
  std::unique_ptr<ModelRegistry> registry = testing::LoadModels();
  ASSERT_NE(registry, nullptr);
  absl::StatusOr<std::unique_ptr<AnimationServer>> second =
      AnimationServer::Start(options, std::move(registry));
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(absl::StrContains(second.status().message(),
                                "cannot listen on --address = 127.0.0.1:"))
      << second.status();
}

}  // namespace
}  // namespace stylemotion::server
