#include "client/load_driver.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/client/test_util.h"

namespace stylemotion::client::loadtest {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using Json = nlohmann::json;

// Exactly one JSON value; false if the text is malformed.
bool ParseJson(const std::string& text, Json* out) {
  *out = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  return !out->is_discarded();
}

// ---------------------------------------------------------------------------
// Loopback rule.

TEST(ValidateLoopbackTarget, AcceptsLoopbackTargets) {
  for (const char* target :
       {"127.0.0.1:50051", "127.1.2.3:1", "localhost:50051", "LOCALHOST:8080",
        "[::1]:50051", "dns:///localhost:50051", "ipv4:127.0.0.1:9000",
        "ipv6:[::1]:9000"}) {
    EXPECT_TRUE(ValidateLoopbackTarget(target).ok()) << target;
  }
}

TEST(ValidateLoopbackTarget, RejectsEverythingElseWithAClearMessage) {
  for (const char* target :
       {"10.0.0.1:50051", "192.168.1.1:50051", "0.0.0.0:50051",
        "128.0.0.1:50051", "example.com:50051", "localhost.example.com:50051",
        "[::]:50051", "[2001:db8::1]:50051", "::1:50051", "127.0.0.1",
        "127.0.0.1:", "127.0.0.1:0", "127.0.0.1:70000", "127.0.0.1:50x",
        "unix:/tmp/socket", "dns://8.8.8.8/localhost:50051",
        "ipv4:127.0.0.1:1,10.0.0.1:1", ""}) {
    const absl::Status status = ValidateLoopbackTarget(target);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << target;
    EXPECT_THAT(std::string(status.message()), HasSubstr("loopback")) << target;
  }
}

// A fake server that holds `capacity` sessions; `stalls` lists the tries
// (counted from 1) that fail whatever N, as a shared machine's hiccups do.
struct FakeProbe {
  FakeProbe(int capacity, std::vector<int> stalls)
      : capacity(capacity), stalls(std::move(stalls)) {}
  int capacity;
  std::vector<int> stalls;
  int tries = 0;
  std::vector<int> probed;
  absl::StatusOr<bool> operator()(int n) {
    ++tries;
    probed.push_back(n);
    for (int stall : stalls) {
      if (stall == tries) return false;
    }
    return n <= capacity;
  }
};

TEST(SearchCapacity, FindsTheKnee) {
  FakeProbe fake{37, {}};
  auto result = SearchCapacity(160, 16, 1, std::ref(fake));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->capacity, 37);
  EXPECT_EQ(result->smallest_failing, 38);
  EXPECT_FALSE(result->probes_exhausted);
  EXPECT_EQ(result->probes, fake.tries);
}

TEST(SearchCapacity, OneStallDoesNotEndTheSearchWhenFailuresAreConfirmed) {
  // The third try (N = 4) stalls.
  FakeProbe confirmed{37, {3}};
  auto result = SearchCapacity(160, 20, 1, std::ref(confirmed));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->capacity, 37);
  EXPECT_EQ(confirmed.probed[2], 4);
  EXPECT_EQ(confirmed.probed[3], 4);  // the retry

  FakeProbe unconfirmed{37, {3}};
  result = SearchCapacity(160, 20, 0, std::ref(unconfirmed));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->capacity, 3);  // what a single try makes of the stall
}

TEST(SearchCapacity, AGenuineFailureFailsEveryTry) {
  FakeProbe fake{5, {}};
  auto result = SearchCapacity(160, 30, 2, std::ref(fake));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->capacity, 5);
  EXPECT_EQ(result->smallest_failing, 6);
  // N = 8 and N = 6 each tried three times.
  EXPECT_EQ(std::count(fake.probed.begin(), fake.probed.end(), 8), 3);
  EXPECT_EQ(std::count(fake.probed.begin(), fake.probed.end(), 6), 3);
}

TEST(SearchCapacity, StopsAtTheBudgetAndTheCapAndOnErrors) {
  FakeProbe small_budget{37, {}};
  auto result = SearchCapacity(160, 3, 1, std::ref(small_budget));
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(small_budget.tries, 3);
  EXPECT_TRUE(result->probes_exhausted);
  EXPECT_EQ(result->capacity, 4);

  FakeProbe capped{37, {}};
  result = SearchCapacity(20, 16, 1, std::ref(capped));
  ASSERT_TRUE(result.ok());
  EXPECT_TRUE(result->reached_cap);
  EXPECT_EQ(result->capacity, 20);

  result = SearchCapacity(160, 16, 1, [](int) -> absl::StatusOr<bool> {
    return absl::UnavailableError("server went away");
  });
  EXPECT_EQ(result.status().code(), absl::StatusCode::kUnavailable);
}

TEST(CapacityOptions, ConfirmFailuresIsBounded) {
  CapacityOptions options;
  options.confirm_failures = -1;
  EXPECT_THAT(Validate(options).message(), HasSubstr("confirm_failures"));
  options.confirm_failures = 6;
  EXPECT_FALSE(Validate(options).ok());
  options.confirm_failures = 0;
  EXPECT_TRUE(Validate(options).ok()) << Validate(options);
}

TEST(LoadTestOptions, DefaultsAreValidAndRemoteServersAreRefused) {
  Options options;
  EXPECT_TRUE(Validate(options).ok()) << Validate(options);
  options.server = "10.1.2.3:50051";
  EXPECT_EQ(Validate(options).code(), absl::StatusCode::kInvalidArgument);
  // Run refuses before connecting.
  EXPECT_EQ(loadtest::Run(options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LoadTestOptions, BoundsAreEnforced) {
  Options options;
  options.duration = absl::Seconds(601);
  EXPECT_THAT(std::string(Validate(options).message()),
              HasSubstr("Options::duration"));
  options = Options();
  options.ramp = options.duration;
  EXPECT_THAT(std::string(Validate(options).message()),
              HasSubstr("Options::ramp"));
  options = Options();
  options.styles_per_session = 3;
  EXPECT_FALSE(Validate(options).ok());
  options = Options();
  options.disconnect_fraction = 1.5;
  EXPECT_FALSE(Validate(options).ok());
  options = Options();
  options.sessions = 0;
  EXPECT_FALSE(Validate(options).ok());
  CapacityOptions capacity;
  capacity.probe_duration = absl::Seconds(1000);
  EXPECT_FALSE(Validate(capacity).ok());
  SweepOptions sweep;
  EXPECT_THAT(std::string(Validate(sweep).message()),
              HasSubstr("SweepOptions::sessions"));
  sweep.sessions = {1, 0};
  EXPECT_THAT(std::string(Validate(sweep).message()),
              HasSubstr("sessions = 0"));
  sweep.sessions = {1, 2};
  EXPECT_TRUE(Validate(sweep).ok());
}

TEST(LoadTestOptions, EveryBoundNamesItsOption) {
  struct Case {
    std::string field;
    std::function<void(Options*)> edit;
  };
  const double nan = std::nan("");
  for (const Case& c : std::vector<Case>{
           {"model_id", [](Options* o) { o->model_id.clear(); }},
           {"mode",
            [](Options* o) { o->mode = v1::INTERPOLATION_MODE_UNSPECIFIED; }},
           {"sessions", [](Options* o) { o->sessions = 100000; }},
           {"channels", [](Options* o) { o->channels = 0; }},
           {"characters_per_stream",
            [](Options* o) { o->characters_per_stream = 0; }},
           {"pause_sessions",
            [](Options* o) {
              o->characters_per_stream = 4;
              o->pause_sessions = true;
            }},
           {"duration", [](Options* o) { o->duration = absl::ZeroDuration(); }},
           {"ramp", [](Options* o) { o->ramp = absl::Seconds(-1); }},
           {"gibbs_iterations", [](Options* o) { o->gibbs_iterations = -1; }},
           {"style_interval",
            [](Options* o) { o->style_interval = absl::Milliseconds(50); }},
           {"style_interval",
            [](Options* o) { o->style_interval = absl::Seconds(-1); }},
           {"max_transition",
            [](Options* o) { o->max_transition = absl::Seconds(61); }},
           {"disconnect_fraction",
            [nan](Options* o) { o->disconnect_fraction = nan; }},
           {"server_pid", [](Options* o) { o->server_pid = -1; }},
           {"end_grace", [](Options* o) { o->end_grace = absl::Seconds(61); }},
           {"connect_timeout",
            [](Options* o) { o->connect_timeout = absl::ZeroDuration(); }},
       }) {
    SCOPED_TRACE(c.field);
    Options options;
    c.edit(&options);
    const absl::Status status = Validate(options);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_THAT(std::string(status.message()),
                HasSubstr("Options::" + c.field));
  }
  struct CapacityCase {
    std::string field;
    std::function<void(CapacityOptions*)> edit;
  };
  for (const CapacityCase& c : std::vector<CapacityCase>{
           {"max_sessions_cap",
            [](CapacityOptions* o) { o->max_sessions_cap = 0; }},
           {"max_probes", [](CapacityOptions* o) { o->max_probes = 65; }},
           {"settle",
            [](CapacityOptions* o) { o->settle = absl::Seconds(-1); }},
           {"capacity probe",
            [](CapacityOptions* o) { o->base.model_id.clear(); }},
       }) {
    SCOPED_TRACE(c.field);
    CapacityOptions options;
    c.edit(&options);
    EXPECT_THAT(std::string(Validate(options).message()), HasSubstr(c.field));
  }
  SweepOptions sweep;
  sweep.sessions = {1, 2};
  sweep.settle = absl::Seconds(61);
  EXPECT_THAT(std::string(Validate(sweep).message()),
              HasSubstr("SweepOptions::settle"));
}

// ---------------------------------------------------------------------------
// Percentiles.

TEST(Percentile, UsesNearestRank) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(Percentile(v, 50), 50);
  EXPECT_EQ(Percentile(v, 95), 95);
  EXPECT_EQ(Percentile(v, 99), 99);
  EXPECT_EQ(Percentile(v, 100), 100);
  EXPECT_EQ(Percentile(v, 0.5), 1);
  EXPECT_EQ(Percentile({7}, 50), 7);
  EXPECT_EQ(Percentile({7}, 99), 7);
  EXPECT_EQ(Percentile({}, 99), 0);
  // The samples need not be sorted.
  EXPECT_EQ(Percentile({9, 1, 5, 3, 7}, 50), 5);
  EXPECT_EQ(Percentile({9, 1, 5, 3, 7}, 100), 9);
  // 10 samples: p50 is the 5th, p95 and p99 the 10th.
  const std::vector<double> ten = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_EQ(Percentile(ten, 50), 5);
  EXPECT_EQ(Percentile(ten, 95), 10);
  EXPECT_EQ(Percentile(ten, 90), 9);
}

TEST(Summarize, SortsAndSummarizesEverySample) {
  std::vector<double> samples;
  for (int i = 1000; i >= 1; --i) samples.push_back(i * 0.001);  // unsorted
  const Summary s = Summarize(samples);
  EXPECT_EQ(s.count, 1000);
  EXPECT_DOUBLE_EQ(s.p50, 0.5);
  EXPECT_DOUBLE_EQ(s.p95, 0.95);
  EXPECT_DOUBLE_EQ(s.p99, 0.99);
  EXPECT_DOUBLE_EQ(s.max, 1.0);
  EXPECT_NEAR(s.mean, 0.5005, 1e-12);
  const Summary empty = Summarize({});
  EXPECT_EQ(empty.count, 0);
  EXPECT_EQ(empty.p99, 0);
  const Summary negative = Summarize({-0.002, 0.001, -0.001});
  EXPECT_DOUBLE_EQ(negative.p50, -0.001);
  EXPECT_DOUBLE_EQ(negative.max, 0.001);
}

// ---------------------------------------------------------------------------
// Report formatting.

Report SampleReport() {
  Report r;
  r.server = "127.0.0.1:1";
  r.model_id = "default_hfcrbm";
  r.model_kind = "HFCRBM";
  r.mode = "multipath";
  r.fps = 30;
  r.sessions = 3;
  r.channels = 1;
  r.styles_per_session = 2;
  r.frames_delivered = 100;
  r.frames_expected = 101;
  r.client_lateness = Summarize({0.001, 0.002, 0.020});
  r.server_lateness = Summarize({0.0005, 0.001});
  r.errors["UNAVAILABLE"] = 2;
  r.error_examples["UNAVAILABLE"] = "server \"shutting\"\n down\x01";
  return r;
}

TEST(ReportToJson, IsWellFormedAndHasEveryField) {
  const std::string text = ReportToJson(SampleReport());
  Json j;
  ASSERT_TRUE(ParseJson(text, &j)) << text;
  ASSERT_TRUE(j.is_object());
  for (const char* key :
       {"server", "model_id", "mode", "fps", "sessions", "channels",
        "frames_delivered", "frames_expected", "frames_held_back",
        "frames_missing", "client_disconnects", "errors", "error_examples",
        "client_lateness_seconds", "server_lateness_seconds",
        "time_to_first_frame_seconds", "style_update_latency_seconds",
        "server_process", "meets_latency_target"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames_delivered"].get<double>(), 100);
  EXPECT_EQ(j["errors"]["UNAVAILABLE"].get<double>(), 2);
  EXPECT_EQ(j["error_examples"]["UNAVAILABLE"].get<std::string>().substr(0, 17),
            "server \"shutting\"");
  EXPECT_DOUBLE_EQ(j["client_lateness_seconds"]["p99"].get<double>(), 0.020);
  EXPECT_EQ(j["client_lateness_seconds"]["count"].get<double>(), 3);
  EXPECT_FALSE(j["server_process"]["measured"].get<bool>());
  EXPECT_TRUE(j["server_process"]["rss_end_kib"].is_null());
  EXPECT_FALSE(j["meets_latency_target"].get<bool>());  // it has errors
}

TEST(MeetsLatencyTarget, NeedsNoErrorsFramesAndP99UnderOnePeriod) {
  Report r = SampleReport();
  std::string reason;
  EXPECT_FALSE(MeetsLatencyTarget(r, &reason));
  EXPECT_THAT(reason, HasSubstr("UNAVAILABLE"));
  r.errors.clear();
  EXPECT_TRUE(MeetsLatencyTarget(r, &reason)) << reason;
  r.client_lateness.p99 = 0.034;
  EXPECT_FALSE(MeetsLatencyTarget(r, &reason));
  EXPECT_THAT(reason, HasSubstr("p99"));
  r.client_lateness.p99 = 0.001;
  // A stalled server: few frames, none late.
  r.frames_delivered = 40;
  EXPECT_FALSE(MeetsLatencyTarget(r, &reason));
  EXPECT_THAT(reason, HasSubstr("only 40 of 101 expected frames arrived"));
  r.frames_delivered = 0;
  EXPECT_FALSE(MeetsLatencyTarget(r, &reason));
  // Sessions held back (never a frame) expect no frames: they fail it too.
  r.frames_delivered = 101;
  r.sessions_opened = r.sessions_started = 3;
  ASSERT_TRUE(MeetsLatencyTarget(r, &reason)) << reason;
  r.sessions_started = 2;
  EXPECT_FALSE(MeetsLatencyTarget(r, &reason));
  EXPECT_THAT(reason, HasSubstr("1 of 3 sessions never received a frame"));
}

TEST(CapacityReportToJson, IsWellFormed) {
  CapacityReport c;
  c.target_seconds = 1.0 / 30;
  c.capacity = 2;
  c.smallest_failing = 3;
  for (int n : {1, 2, 4, 3}) {
    CapacityProbe p;
    p.sessions = n;
    p.passed = n <= 2;
    p.report = SampleReport();
    p.report.sessions = n;
    c.probes.push_back(p);
  }
  const std::string text = CapacityReportToJson(c);
  Json j;
  ASSERT_TRUE(ParseJson(text, &j)) << text;
  EXPECT_EQ(j["capacity"].get<double>(), 2);
  ASSERT_EQ(j["probes"].size(), 4u);
  EXPECT_EQ(j["probes"][2]["report"]["sessions"].get<double>(), 4);
  EXPECT_THAT(FormatCapacityReport(c), HasSubstr("capacity: 2 session(s)"));
}

// ---------------------------------------------------------------------------
// Against the real server binary.

class LoadTestServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = testing::ServerProcess::Start().release();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static testing::ServerProcess* server_;
};
testing::ServerProcess* LoadTestServerTest::server_ = nullptr;

TEST_F(LoadTestServerTest, RunDeliversRealTimeFramesAndCountsDisconnects) {
  ASSERT_NE(server_, nullptr);
  Options options;
  options.server = server_->address();
  options.sessions = 4;
  options.channels = 2;
  options.duration = absl::Seconds(3);
  options.ramp = absl::Milliseconds(300);
  options.gibbs_iterations = 10;
  options.style_interval = absl::Seconds(1);
  options.max_transition = absl::Milliseconds(500);
  options.disconnect_fraction = 0.25;  // one session
  options.server_pid = server_->pid();
  absl::StatusOr<Report> report = loadtest::Run(options);
  ASSERT_TRUE(report.ok()) << report.status();
  const Report& r = *report;
  SCOPED_TRACE(FormatReport(r));

  EXPECT_EQ(r.sessions_opened, 4);
  EXPECT_EQ(r.sessions_started, 4);
  EXPECT_EQ(r.client_disconnects, 1);
  EXPECT_EQ(r.sessions_closed_ok, 3);
  EXPECT_EQ(r.error_count(), 0);
  EXPECT_EQ(r.frames_missing, 0);
  // Three sessions stream ~2.7-3 s, the cancelled one 10-90% of that.
  const double full = r.fps * 3.0;
  EXPECT_GT(r.frames_delivered, static_cast<int64_t>(3 * 0.8 * full));
  EXPECT_LT(r.frames_delivered, static_cast<int64_t>(4 * 1.1 * full));
  EXPECT_NEAR(static_cast<double>(r.frames_delivered),
              static_cast<double>(r.frames_expected),
              0.1 * static_cast<double>(r.frames_expected));
  EXPECT_GT(r.style_updates_sent, 0);
  EXPECT_EQ(r.client_lateness.count, r.frames_delivered);
  EXPECT_EQ(r.server_lateness.count, r.frames_delivered);
  EXPECT_EQ(r.time_to_first_frame.count, 4);
  EXPECT_GT(r.time_to_first_frame.max, 0);
  // Every update is timed to its first frame unless a newer one replaced it
  // first or the session ended before that frame.
  EXPECT_GT(r.style_update_latency.count, 0);
  EXPECT_LE(r.style_update_latency.count, r.style_updates_acknowledged);
  // The server runs 3 frames ahead (its default lookahead), so the first frame
  // made with an update arrives about 3 periods after it; a frame already
  // queued when the update was sent would arrive within one.
  EXPECT_GT(r.style_update_latency.p50, 1.5 / r.fps);
  EXPECT_LE(r.client_lateness.p50, r.client_lateness.p99);
  EXPECT_GE(r.server_lateness.p50, 0);
  EXPECT_TRUE(r.server_stats.measured);
  EXPECT_GT(r.server_stats.rss_end_kib, 0);
  EXPECT_GT(r.server_stats.cpu_seconds, 0);

  Json j;
  const std::string json = ReportToJson(r);
  ASSERT_TRUE(ParseJson(json, &j)) << json;
  EXPECT_EQ(j["frames_delivered"].get<double>(),
            static_cast<double>(r.frames_delivered));
  EXPECT_TRUE(j["client_lateness_seconds"]["p99"].is_number());
  EXPECT_TRUE(j["server_lateness_seconds"]["max"].is_number());
  EXPECT_EQ(j["client_disconnects"].get<double>(), 1);
}

// Crowd mode: 2 streams of 3 characters; half the 4 added characters are
// removed mid-run (RemoveCharacter), every other one ends OK with its stream;
// each character's frames are counted under its own id.
TEST_F(LoadTestServerTest, CrowdModeRunsCharactersOnSharedStreams) {
  ASSERT_NE(server_, nullptr);
  Options options;
  options.server = server_->address();
  options.sessions = 6;
  options.characters_per_stream = 3;
  options.duration = absl::Seconds(3);
  options.ramp = absl::Milliseconds(300);
  options.gibbs_iterations = 10;
  options.style_interval = absl::Seconds(1);
  options.disconnect_fraction = 0.5;
  absl::StatusOr<Report> report = loadtest::Run(options);
  ASSERT_TRUE(report.ok()) << report.status();
  const Report& r = *report;
  SCOPED_TRACE(FormatReport(r));
  EXPECT_EQ(r.streams, 2);
  EXPECT_EQ(r.sessions_opened, 6);
  EXPECT_EQ(r.sessions_started, 6);
  EXPECT_EQ(r.client_disconnects, 2);
  EXPECT_EQ(r.sessions_closed_ok, 4);
  EXPECT_EQ(r.error_count(), 0);
  EXPECT_EQ(r.frames_missing, 0);
  EXPECT_EQ(r.time_to_first_frame.count, 6);
  EXPECT_NEAR(static_cast<double>(r.frames_delivered),
              static_cast<double>(r.frames_expected),
              0.1 * static_cast<double>(r.frames_expected));
  EXPECT_GT(r.style_updates_sent, 0);
  EXPECT_EQ(r.style_update_failures, 0);
  EXPECT_THAT(FormatReport(r), HasSubstr("6 character(s) on 2 stream(s)"));
  Json j;
  ASSERT_TRUE(ParseJson(ReportToJson(r), &j));
  EXPECT_EQ(j["characters_per_stream"].get<double>(), 3);
  EXPECT_EQ(j["streams"].get<double>(), 2);
}

// Beyond the server's --max_characters_per_stream (16) a character is
// refused: the report counts its RESOURCE_EXHAUSTED, the others stream on.
TEST_F(LoadTestServerTest, CrowdModeCountsRefusedCharacters) {
  ASSERT_NE(server_, nullptr);
  Options options;
  options.server = server_->address();
  options.sessions = 18;  // the stream's own session and 17 characters
  options.characters_per_stream = 18;
  options.duration = absl::Seconds(2);
  options.ramp = absl::Milliseconds(200);
  options.gibbs_iterations = 5;
  options.style_interval = absl::ZeroDuration();
  absl::StatusOr<Report> report = loadtest::Run(options);
  ASSERT_TRUE(report.ok()) << report.status();
  const Report& r = *report;
  SCOPED_TRACE(FormatReport(r));
  EXPECT_EQ(r.sessions_started, 17);
  EXPECT_EQ(r.sessions_closed_ok, 17);
  ASSERT_EQ(r.error_count(), 1);
  EXPECT_EQ(r.errors.at("RESOURCE_EXHAUSTED"), 1);
  EXPECT_THAT(r.error_examples.at("RESOURCE_EXHAUSTED"),
              HasSubstr("max_characters_per_stream"));
  std::string reason;
  EXPECT_FALSE(MeetsLatencyTarget(r, &reason));
  EXPECT_THAT(reason, HasSubstr("RESOURCE_EXHAUSTED x1"));
}

// A capacity search small enough for a test: up to 4 one-style sessions, 2 s
// probes.
CapacityOptions SmallCapacitySearch(const std::string& server) {
  CapacityOptions options;
  options.base.server = server;
  options.base.gibbs_iterations = 10;
  options.base.ramp = absl::Milliseconds(200);
  options.base.styles_per_session = 1;
  options.max_sessions_cap = 4;
  options.probe_duration = absl::Seconds(2);
  options.max_probes = 4;
  options.settle = absl::Milliseconds(300);
  return options;
}

TEST_F(LoadTestServerTest, FindCapacityWithALowCapCompletes) {
  ASSERT_NE(server_, nullptr);
  CapacityOptions options = SmallCapacitySearch(server_->address());
  int probes_seen = 0;
  options.on_probe = [&](int, const Report&, bool, const std::string&) {
    ++probes_seen;
  };
  absl::StatusOr<CapacityReport> result = FindCapacity(options);
  ASSERT_TRUE(result.ok()) << result.status();
  SCOPED_TRACE(FormatCapacityReport(*result));
  EXPECT_GE(result->probes.size(), 1u);
  EXPECT_LE(result->probes.size(), 4u);
  EXPECT_EQ(probes_seen, static_cast<int>(result->probes.size()));
  EXPECT_EQ(result->probes[0].sessions, 1);
  EXPECT_GE(result->capacity, 0);
  EXPECT_LE(result->capacity, 4);
  EXPECT_NEAR(result->target_seconds, 1.0 / 30, 1e-9);
  if (result->reached_cap) {
    EXPECT_EQ(result->capacity, 4);
  }
  Json j;
  ASSERT_TRUE(ParseJson(CapacityReportToJson(*result), &j));
  EXPECT_EQ(j["capacity"].get<double>(), result->capacity);
}

// An operator's mistakes end the run at once with what to fix: nothing
// listening on the port, or a model the server does not host.
TEST_F(LoadTestServerTest, NoServerOrAnUnknownModelEndsTheRunAtOnce) {
  ASSERT_NE(server_, nullptr);
  Options options;
  options.sessions = 1;
  options.duration = absl::Seconds(2);
  options.ramp = absl::ZeroDuration();
  options.connect_timeout = absl::Seconds(1);
  {
    // A port that was free a moment ago: nothing listens there.
    const int sock = socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(sock, 0);
    sockaddr_in addr = {};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    socklen_t len = sizeof(addr);
    ASSERT_EQ(getsockname(sock, reinterpret_cast<sockaddr*>(&addr), &len), 0);
    close(sock);
    options.server = absl::StrCat("127.0.0.1:", ntohs(addr.sin_port));
  }
  const absl::Time start = absl::Now();
  absl::StatusOr<Report> report = loadtest::Run(options);
  EXPECT_EQ(report.status().code(), absl::StatusCode::kUnavailable)
      << report.status();
  EXPECT_THAT(std::string(report.status().message()),
              HasSubstr("is stylemotion-server running there?"));
  EXPECT_LT(absl::Now() - start, absl::Seconds(10));

  options.server = server_->address();
  options.model_id = "no_such_model";
  report = loadtest::Run(options);
  EXPECT_EQ(report.status().code(), absl::StatusCode::kNotFound)
      << report.status();
  EXPECT_THAT(std::string(report.status().message()),
              HasSubstr("DescribeModel(\"no_such_model\")"));
}

// A server that dies during a probe is not a capacity limit: the search stops
// with UNAVAILABLE and says what the probes before it found.
TEST(FindCapacity, AServerThatDiesStopsTheSearch) {
  std::unique_ptr<testing::ServerProcess> dying =
      testing::ServerProcess::Start();
  ASSERT_NE(dying, nullptr);
  CapacityOptions options = SmallCapacitySearch(dying->address());
  std::thread killer;
  options.on_probe = [&](int probe, const Report&, bool, const std::string&) {
    if (probe != 1) return;
    // One second into the second probe.
    killer = std::thread([&] {
      absl::SleepFor(absl::Milliseconds(1300));
      kill(dying->pid(), SIGKILL);
    });
  };
  absl::StatusOr<CapacityReport> result = FindCapacity(options);
  if (killer.joinable()) killer.join();
  EXPECT_EQ(result.status().code(), absl::StatusCode::kUnavailable)
      << result.status();
  EXPECT_THAT(std::string(result.status().message()),
              HasSubstr("capacity search stopped at N="));
  EXPECT_THAT(std::string(result.status().message()),
              HasSubstr("probes so far: N=1 "));
}

// --sweep runs one probe per N, prints one JSON object and draws the plot.
TEST_F(LoadTestServerTest, BinarySweepsAndPlots) {
  ASSERT_NE(server_, nullptr);
  testing::CommandResult run = testing::RunCommand(
      {STYLEMOTION_LOADTEST_PATH, absl::StrCat("--server=", server_->address()),
       "--sweep=1,2", "--probe_seconds=1", "--ramp_seconds=0", "--gibbs=10",
       "--json", "--plot_png=sweep.png"},
      absl::Seconds(60));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  Json j;
  ASSERT_TRUE(ParseJson(run.out, &j)) << run.out;
  ASSERT_EQ(j["probes"].size(), 2u);
  EXPECT_EQ(j["probes"][1]["sessions"].get<double>(), 2);
  EXPECT_NEAR(j["target_seconds"].get<double>(), 1.0 / 30, 1e-9);
  std::ifstream png("sweep.png", std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

// A plot that cannot be written is a usage error before the probes run.
TEST_F(LoadTestServerTest, BinaryChecksThePlotPathFirst) {
  ASSERT_NE(server_, nullptr);
  testing::CommandResult run = testing::RunCommand(
      {STYLEMOTION_LOADTEST_PATH, absl::StrCat("--server=", server_->address()),
       "--sweep=1,2", "--probe_seconds=5",
       "--plot_png=/nonexistent/dir/sweep.png"},
      absl::Seconds(60));
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_THAT(run.err, HasSubstr("--plot_png=/nonexistent/dir/sweep.png: "
                                 "cannot write in '/nonexistent/dir/'"));
  EXPECT_THAT(run.out, Not(HasSubstr("N=1")));  // no probe ran
}

TEST_F(LoadTestServerTest, BinaryRefusesRemoteServersAndPrintsJson) {
  ASSERT_NE(server_, nullptr);
  testing::CommandResult refused = testing::RunCommand(
      {STYLEMOTION_LOADTEST_PATH, "--server=10.0.0.1:50051", "--sessions=1"},
      absl::Seconds(20));
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.err, HasSubstr("loopback"));

  testing::CommandResult run = testing::RunCommand(
      {STYLEMOTION_LOADTEST_PATH, absl::StrCat("--server=", server_->address()),
       "--sessions=1", "--duration_seconds=1", "--ramp_seconds=0", "--gibbs=10",
       "--json"},
      absl::Seconds(30));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  Json j;
  ASSERT_TRUE(ParseJson(run.out, &j)) << run.out;
  EXPECT_GT(j["frames_delivered"].get<double>(), 0);
  EXPECT_EQ(j["error_count"].get<double>(), 0);
}

}  // namespace
}  // namespace stylemotion::client::loadtest
