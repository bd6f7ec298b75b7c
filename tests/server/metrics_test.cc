// The /metrics listener: the Prometheus text itself, and a scrape of a running
// server whose counters follow what its clients did.
#include "server/metrics.h"

#include <httplib.h>

#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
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
  EXPECT_THAT(text, HasSubstr("# TYPE stylemotion_sessions_active gauge\n"
                              "stylemotion_sessions_active 3\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_sessions_max 64\n"));
  EXPECT_THAT(text, HasSubstr("# TYPE stylemotion_frames_generated_total "
                              "counter\nstylemotion_frames_generated_total "
                              "1234\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_generation_seconds_total 1.5\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_bakes_failed_total 2\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_serving 1\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_events_dropped_total 5\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_frames_held_back_total 7\n"));
  // Every sample belongs to a family whose HELP and TYPE lines came before
  // it (a histogram's samples are <family>_bucket, _sum and _count).
  std::map<std::string, std::string> types;  // family -> type
  int helps = 0, samples = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (line.empty()) continue;
    if (absl::StartsWith(line, "# HELP ")) {
      ++helps;
      continue;
    }
    if (absl::StartsWith(line, "# TYPE ")) {
      std::vector<std::string> parts = absl::StrSplit(line, ' ');
      ASSERT_EQ(parts.size(), 4u) << line;
      types[parts[2]] = parts[3];
      continue;
    }
    ++samples;
    std::string name(line.substr(0, line.find_first_of("{ ")));
    if (types.count(name) == 0) {
      for (const char* suffix : {"_bucket", "_sum", "_count"}) {
        if (absl::EndsWith(name, suffix)) {
          const std::string family =
              name.substr(0, name.size() - strlen(suffix));
          if (types.count(family) > 0 && types[family] == "histogram")
            name = family;
        }
      }
    }
    EXPECT_EQ(types.count(name), 1u) << "no TYPE before " << line;
  }
  EXPECT_EQ(helps, static_cast<int>(types.size()));
  EXPECT_GT(samples, helps);
}

// Sessions and frames by tenant and model, label values escaped.
TEST(ToPrometheusText, LabelsSessionsAndFramesByTenantAndModel) {
  ServerMetrics m;
  m.scheduler.by_tenant_model[{"alice", "default_hfcrbm"}] = {2, 5, 900};
  m.scheduler.by_tenant_model[{"b\"o\\b", "default_fcrbm"}] = {0, 1, 30};
  const std::string text = ToPrometheusText(m);
  EXPECT_THAT(text, HasSubstr("stylemotion_tenant_sessions_active{tenant="
                              "\"alice\",model=\"default_hfcrbm\"} 2\n"));
  EXPECT_THAT(text, HasSubstr("stylemotion_tenant_sessions_admitted_total{"
                              "tenant=\"alice\",model=\"default_hfcrbm\"} 5\n"));
  EXPECT_THAT(text,
              HasSubstr("stylemotion_tenant_frames_generated_total{tenant="
                        "\"b\\\"o\\\\b\",model=\"default_fcrbm\"} 30\n"));
}

// Counters are exact integers however large (a float format would print
// 1.23457e+06 and lose increments).
TEST(ToPrometheusText, PrintsLargeCountersExactly) {
  ServerMetrics m;
  m.scheduler.frames_generated = 1234567891;
  EXPECT_THAT(ToPrometheusText(m),
              HasSubstr("stylemotion_frames_generated_total 1234567891\n"));
}

// The certificate's expiry is a gauge with TLS, and absent in plaintext, where
// an alert on "expires within 14 days" must not fire.
TEST(ToPrometheusText, GivesTheCertificateExpiryOnlyWithTls) {
  ServerMetrics m;
  const char* kName = "stylemotion_tls_certificate_expiry_timestamp_seconds";
  EXPECT_THAT(ToPrometheusText(m), ::testing::Not(HasSubstr(kName)));
  m.tls_certificate_expiry_unix_seconds = 1797638400;
  EXPECT_THAT(ToPrometheusText(m),
              HasSubstr(absl::StrCat("# TYPE ", kName, " gauge\n", kName,
                                     " 1797638400\n")));
}

TEST(ToPrometheusText, WritesHistogramsAsCumulativeBucketsSumAndCount) {
  LatencyHistogram lateness({0.001, 0.01});
  lateness.Observe(absl::Microseconds(200));
  lateness.Observe(absl::Milliseconds(4));
  lateness.Observe(absl::Seconds(2));
  ServerMetrics m;
  m.frame_lateness = lateness.Read();
  const std::string text = ToPrometheusText(m);
  EXPECT_THAT(
      text,
      HasSubstr("# TYPE stylemotion_frame_lateness_seconds histogram\n"
                "stylemotion_frame_lateness_seconds_bucket{le=\"0.001\"} 1\n"
                "stylemotion_frame_lateness_seconds_bucket{le=\"0.01\"} 2\n"
                "stylemotion_frame_lateness_seconds_bucket{le=\"+Inf\"} 3\n"
                "stylemotion_frame_lateness_seconds_sum 2.0042\n"
                "stylemotion_frame_lateness_seconds_count 3\n"));
  for (const char* name :
       {"stylemotion_step_seconds", "stylemotion_time_to_first_frame_seconds",
        "stylemotion_style_update_delay_seconds"}) {
    EXPECT_THAT(text, HasSubstr(absl::StrCat("# TYPE ", name, " histogram\n")));
    EXPECT_THAT(text, HasSubstr(absl::StrCat(name, "_count 0\n")));
  }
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

  // The latency histograms: one first frame per session, a lateness per
  // real-time frame (these sessions ran as fast as read: none), a step per
  // pass that generated.
  EXPECT_EQ(MetricValue(text, "stylemotion_time_to_first_frame_seconds_count"),
            2)
      << text;
  EXPECT_EQ(MetricValue(text, "stylemotion_frame_lateness_seconds_count"), 0)
      << text;
  EXPECT_GT(MetricValue(text, "stylemotion_step_seconds_count"), 0) << text;
  EXPECT_LE(MetricValue(text, "stylemotion_step_seconds_count"), 40) << text;
  // Each update found a frame after it except the ones that arrived together
  // (a later one restarts the clock) or after the 30th frame.
  EXPECT_GE(MetricValue(text, "stylemotion_style_update_delay_seconds_count"),
            0)
      << text;
  EXPECT_LE(MetricValue(text, "stylemotion_style_update_delay_seconds_count"),
            30)
      << text;

  // Any other path is 404.
  httplib::Client client("127.0.0.1", server->metrics_port());
  httplib::Result other = client.Get("/");
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 404);
}

// A real-time session: every frame's write counts its lateness, and a style
// update sent mid-stream is counted once, when the first frame made with it
// leaves (bounds are loose: this asserts what is counted, not how fast).
TEST(MetricsHttp, RealTimeFramesAndAStyleUpdateAreTimed) {
  ServerOptions options;
  options.metrics_address = "127.0.0.1:0";
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  constexpr int kFrames = 20;
  {
    SessionCall call(Connect(server->port()));
    ASSERT_TRUE(
        call.Write(OpenRequest("march", v1::PACING_REAL_TIME, kFrames)));
    v1::Frame frame;
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(call.ReadFrame(&frame));
    ASSERT_TRUE(call.Write(StyleRequest("quickwalk", 0.5)));
    EXPECT_TRUE(call.Finish().ok());
  }
  ASSERT_TRUE(
      WaitFor([&] { return server->service().active_sessions() == 0; }));
  int status = 0;
  const std::string text = Scrape(server->metrics_port(), &status);
  EXPECT_EQ(MetricValue(text, "stylemotion_frame_lateness_seconds_count"),
            kFrames)
      << text;
  EXPECT_EQ(MetricValue(text, "stylemotion_time_to_first_frame_seconds_count"),
            1)
      << text;
  EXPECT_EQ(MetricValue(text, "stylemotion_style_update_delay_seconds_count"),
            1)
      << text;
  const double delay =
      MetricValue(text, "stylemotion_style_update_delay_seconds_sum");
  EXPECT_GT(delay, 0) << text;
  EXPECT_LT(delay, 5) << text;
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

// A second listener on a port already scraped fails rather than sharing it.
TEST(MetricsHttp, APortInUseIsUnavailable) {
  auto first = MetricsHttpServer::Start("127.0.0.1:0", [] { return "a"; });
  ASSERT_TRUE(first.ok()) << first.status();
  const std::string address = absl::StrCat("127.0.0.1:", (*first)->port());
  auto second = MetricsHttpServer::Start(address, [] { return "b"; });
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(absl::StrContains(second.status().message(),
                                "cannot listen on --metrics_address"))
      << second.status();
}

}  // namespace
}  // namespace stylemotion::server
