// The /metrics listener: the Prometheus text itself, and a scrape of a running
// server whose counters follow what its clients did.
#include "server/metrics.h"

#include <httplib.h>

#include <string>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/metrics_http.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

using testing::Connect;
using ::testing::HasSubstr;
using testing::LoadModels;
using testing::OpenRequest;
using testing::SessionCall;
using testing::StartServer;
using testing::StyleRequest;
using testing::WaitFor;

TEST(ToPrometheusText, HasHelpTypeAndValueForEachMetric) {
  ServerMetrics m;
  m.scheduler.active_sessions = 3;
  m.scheduler.frames_generated = 1234;
  m.scheduler.generation_time = absl::Milliseconds(1500);
  m.max_sessions = 64;
  m.bakes_failed = 2;
  m.scheduler.events_dropped = 5;
  m.scheduler.frames_held_back = 7;
  const std::string text = ToPrometheusText(m);
  EXPECT_THAT(text,
              HasSubstr("# TYPE stylemotion_sessions_active gauge\n"
                        "stylemotion_sessions_active 3\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_sessions_max 64\n"));
  EXPECT_THAT(text,
              HasSubstr("# TYPE stylemotion_frames_generated_total "
                        "counter\nstylemotion_frames_generated_total "
                        "1234\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_generation_seconds_total 1.5\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_bakes_failed_total 2\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_serving 1\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_events_dropped_total 5\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_frames_held_back_total 7\n"));
  // Every sample line has a HELP and a TYPE line before it.
  int samples = 0, helps = 0, types = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (line.empty()) continue;
    if (absl::StartsWith(line, "# HELP ")) {
      ++helps;
    } else if (absl::StartsWith(line, "# TYPE ")) {
      ++types;
    } else {
      ++samples;
    }
  }
  EXPECT_EQ(samples, helps);
  EXPECT_EQ(samples, types);
}

std::string Scrape(int port, int* status) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(5, 0);
  httplib::Result result = client.Get("/metrics");
  *status = result ? result->status : -1;
  return result ? result->body : "";
}

// The value of `name`'s sample in `text`; -1 when it has none.
double MetricValue(const std::string& text, const std::string& name) {
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (absl::StartsWith(line, name + " ")) {
      double value = 0;
      if (absl::SimpleAtod(line.substr(name.size() + 1), &value)) return value;
    }
  }
  return -1;
}

TEST(MetricsHttp, AScrapeFollowsTheServersCounters) {
  ServerOptions options;
  options.metrics_address = "127.0.0.1:0";
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  ASSERT_GT(server->metrics_port(), 0);
  int status = 0;
  EXPECT_THAT(Scrape(server->metrics_port(), &status),
              HasSubstr("stylemotion_sessions_active 0\n"));
  EXPECT_EQ(status, 200);

  // One session of 10 frames, one bad bake.
  {
    SessionCall call(Connect(server->port()));
    ASSERT_TRUE(
        call.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 10)));
    EXPECT_TRUE(call.Finish().ok());
  }
  {
    auto stub = v1::AnimationService::NewStub(Connect(server->port()));
    grpc::ClientContext context;
    v1::BakeRequest request;
    request.set_model_id("nope");
    v1::BakeResponse response;
    EXPECT_FALSE(stub->Bake(&context, request, &response).ok());
  }
  // A client that sends updates faster than it reads loses events (8 fit),
  // never frames, and the counter says so.
  {
    SessionCall call(Connect(server->port()));
    ASSERT_TRUE(
        call.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 30)));
    for (int i = 0; i < 40; ++i) {
      ASSERT_TRUE(call.Write(StyleRequest(i % 2 ? "march" : "quickwalk", 1)));
    }
    std::vector<v1::SessionResponse> responses;
    EXPECT_TRUE(call.Finish(&responses).ok());
    int frames = 0;
    for (const v1::SessionResponse& r : responses) frames += r.has_frame();
    EXPECT_EQ(frames, 30);
  }
  ASSERT_TRUE(
      WaitFor([&] { return server->service().active_sessions() == 0; }));
  const std::string text = Scrape(server->metrics_port(), &status);
  EXPECT_THAT(text, HasSubstr("stylemotion_sessions_admitted_total 2\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_frames_generated_total 40\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_bakes_failed_total 1\n"));
  // How many events a burst loses depends on timing (scheduler_test counts
  // them exactly); the counter is there and counts none it should not.
  EXPECT_GE(MetricValue(text, "stylemotion_events_dropped_total"), 0) << text;
  EXPECT_LE(MetricValue(text, "stylemotion_events_dropped_total"), 40) << text;

  // Any other path is 404.
  httplib::Client client("127.0.0.1", server->metrics_port());
  httplib::Result other = client.Get("/");
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 404);
}

TEST(MetricsHttp, ABadAddressIsRefused) {
  auto metrics = MetricsHttpServer::Start("nonsense", [] { return ""; });
  EXPECT_EQ(metrics.status().code(), absl::StatusCode::kInvalidArgument);
  ServerOptions options;
  options.metrics_address = "127.0.0.1:99999";
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  ASSERT_NE(registry, nullptr);
  options.address = "127.0.0.1:0";
  auto server = AnimationServer::Start(options, std::move(registry));
  EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace stylemotion::server
