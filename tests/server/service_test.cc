// AnimationService end to end: an in-process server on a loopback port and real
// gRPC channels.
#include "server/service.h"

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/client_unary_call.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "protos/health.grpc.pb.h"
#include "protos/reflection.pb.h"
#include "server/outbox.h"
#include "server/session.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

using testing::Connect;
using testing::ControlRequest;
using testing::OpenRequest;
using testing::SessionCall;
using testing::StartServer;
using testing::StyleRequest;
using testing::TimedStyleRequest;
using testing::WaitFor;
using testing::Weight;

float WeightOf(const v1::Frame& frame, const std::string& style) {
  for (const v1::StyleWeight& w : frame.style()) {
    if (w.style() == style) return w.weight();
  }
  return 0;
}

// A blocking Bake that gives up after `timeout`.
grpc::Status BakeWithin(v1::AnimationService::Stub& stub,
                        const v1::BakeRequest& request, absl::Duration timeout,
                        v1::BakeResponse* response) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
  return stub.Bake(&context, request, response);
}

// A one-style bake that keeps a worker busy for minutes (10000 Gibbs
// iterations a frame), for the bake-capacity tests.
v1::BakeRequest SlowBake() {
  v1::BakeRequest request;
  request.set_model_id("default_hfcrbm");
  *request.add_schedule()->add_style() = Weight("march", 1);
  request.set_duration_seconds(20);
  request.set_gibbs_iterations(10000);
  return request;
}

// A Bake in flight: Start() sends it, `done` is notified with its status.
struct AsyncBake {
  void Start(v1::AnimationService::Stub& stub, v1::BakeRequest bake) {
    request = std::move(bake);
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(60)));
    stub.async()->Bake(&context, &request, &response,
                       [this](grpc::Status result) {
                         status = std::move(result);
                         done.Notify();
                       });
  }
  v1::BakeRequest request;
  grpc::ClientContext context;
  v1::BakeResponse response;
  absl::Notification done;
  grpc::Status status;
};

bool SameMotion(const v1::Frame& a, const v1::Frame& b) {
  v1::Frame x = a, y = b;
  x.clear_lateness_seconds();
  y.clear_lateness_seconds();
  x.clear_due_unix_micros();
  y.clear_due_unix_micros();
  x.clear_style();
  y.clear_style();
  return x.SerializeAsString() == y.SerializeAsString();
}

// The frame from which the (last) KIND_STYLE_UPDATED event naming `style`
// says its update applies; 0 when there is none.
uint64_t UpdateAppliesFrom(const std::vector<v1::SessionEvent>& events,
                           const std::string& style) {
  uint64_t from = 0;
  for (const v1::SessionEvent& event : events) {
    if (event.kind() == v1::SessionEvent::KIND_STYLE_UPDATED &&
        absl::StrContains(event.message(), style)) {
      from = event.frame_index();
    }
  }
  return from;
}

// Reads `count` frames (and the events between them).
std::vector<v1::Frame> ReadFrames(
    SessionCall* call, int count,
    std::vector<v1::SessionEvent>* events = nullptr) {
  std::vector<v1::Frame> frames;
  v1::Frame frame;
  while (static_cast<int>(frames.size()) < count &&
         call->ReadFrame(&frame, events)) {
    frames.push_back(frame);
  }
  return frames;
}

// Sends `messages` as they are (raw bytes) on a Session call, half-closes,
// reads whatever comes back and returns how the call ended.
grpc::Status RawSessionStatus(grpc::Channel* channel,
                              const std::vector<std::string>& messages,
                              int* responses_read) {
  const grpc::internal::RpcMethod method(
      "/stylemotion.v1.AnimationService/Session",
      grpc::internal::RpcMethod::BIDI_STREAMING);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
  std::unique_ptr<grpc::ClientReaderWriter<grpc::ByteBuffer, grpc::ByteBuffer>>
      stream(grpc::internal::ClientReaderWriterFactory<
             grpc::ByteBuffer, grpc::ByteBuffer>::Create(channel, method,
                                                         &context));
  for (const std::string& bytes : messages) {
    grpc::Slice slice(bytes);
    if (!stream->Write(grpc::ByteBuffer(&slice, 1))) break;
  }
  stream->WritesDone();
  grpc::ByteBuffer response;
  *responses_read = 0;
  while (stream->Read(&response)) ++*responses_read;
  return stream->Finish();
}

class ServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ServerOptions options;
    options.max_sessions = 8;
    options.max_message_bytes = 1 << 20;
    server_ = StartServer(options).release();
    ASSERT_NE(server_, nullptr);
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(server_, nullptr);
    channel_ = Connect(server_->port());
  }
  void TearDown() override {
    // Every test leaves no session behind.
    EXPECT_TRUE(WaitFor([] {
      return server_->service().active_sessions() == 0;
    })) << server_->service().active_sessions()
        << " sessions still active";
  }
  // Opens a session with `open`, sends `then`, and returns how the call ended.
  grpc::Status CallStatus(const std::vector<v1::SessionRequest>& requests) {
    SessionCall call(channel_, absl::Seconds(10));
    for (const v1::SessionRequest& request : requests) {
      if (!call.Write(request)) break;
    }
    return call.Finish();
  }

  static AnimationServer* server_;
  std::shared_ptr<grpc::Channel> channel_;
};

AnimationServer* ServiceTest::server_ = nullptr;

TEST_F(ServiceTest, ListModelsReturnsTheDefaultModels) {
  auto stub = v1::AnimationService::NewStub(channel_);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
  v1::ListModelsResponse response;
  ASSERT_TRUE(stub->ListModels(&context, {}, &response).ok());
  std::map<std::string, v1::ModelInfo> models;
  for (const v1::ModelInfo& info : response.models()) models[info.id()] = info;
  ASSERT_EQ(models.count("default_hfcrbm"), 1u);
  ASSERT_EQ(models.count("default_fcrbm"), 1u);
  const v1::ModelInfo& hfcrbm = models["default_hfcrbm"];
  EXPECT_EQ(hfcrbm.kind(), v1::MODEL_KIND_HFCRBM);
  EXPECT_EQ(models["default_fcrbm"].kind(), v1::MODEL_KIND_FCRBM);
  EXPECT_DOUBLE_EQ(hfcrbm.fps(), 30);
  EXPECT_EQ(hfcrbm.styles_size(), 8);
  EXPECT_EQ(hfcrbm.modes_size(), 2);
  EXPECT_GT(hfcrbm.seed_clips_size(), 0);
  EXPECT_GT(hfcrbm.seed_frames(), 0);
  EXPECT_FALSE(hfcrbm.has_skeleton());  // sent once, by DescribeModel
  EXPECT_FALSE(hfcrbm.provenance().empty());
}

TEST_F(ServiceTest, DescribeModelIncludesTheSkeleton) {
  auto stub = v1::AnimationService::NewStub(channel_);
  for (const std::string id : {"default_hfcrbm", "default_fcrbm"}) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
    v1::DescribeModelRequest request;
    request.set_model_id(id);
    v1::ModelInfo info;
    ASSERT_TRUE(stub->DescribeModel(&context, request, &info).ok()) << id;
    const v1::Skeleton& skeleton = info.skeleton();
    ASSERT_EQ(skeleton.joints_size(), 31) << id;
    EXPECT_EQ(skeleton.end_offsets_size(), 31);
    EXPECT_EQ(skeleton.joints(0).name(), "root");
    EXPECT_EQ(skeleton.joints(0).parent(), -1);
    for (int j = 1; j < skeleton.joints_size(); ++j) {
      EXPECT_GE(skeleton.joints(j).parent(), 0);
      EXPECT_LT(skeleton.joints(j).parent(), j);
    }
    EXPECT_EQ(skeleton.euler_order(), "ZXY");
    EXPECT_EQ(skeleton.coordinates(), v1::COORDINATE_SYSTEM_NATIVE);
  }
}

TEST_F(ServiceTest, DescribeModelOfAnUnknownIdIsNotFound) {
  auto stub = v1::AnimationService::NewStub(channel_);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
  v1::DescribeModelRequest request;
  request.set_model_id("nope");
  v1::ModelInfo info;
  const grpc::Status status = stub->DescribeModel(&context, request, &info);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "model_id"))
      << status.error_message();
}

TEST_F(ServiceTest, RealTimeStreamingDeliversFramesAtTheModelRate) {
  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  v1::Frame frame;
  ASSERT_TRUE(call.ReadFrame(&frame));
  EXPECT_EQ(frame.index(), 0u);
  EXPECT_DOUBLE_EQ(call.started().fps(), 30);
  EXPECT_EQ(call.started().skeleton().joints_size(), 31);
  const absl::Time start = absl::Now();
  // Frame 0 was due about when it arrived (same clock: loopback), and each
  // later frame a whole number of periods after it: one a frame, more if a
  // stalled reader made the server hold generation back.
  const int64_t first_due = frame.due_unix_micros();
  EXPECT_LT(std::abs(absl::ToUnixMicros(start) - first_due), 1000000);
  int64_t last_due = first_due;
  double max_lateness = 0;
  for (uint64_t i = 1; i <= 60; ++i) {
    ASSERT_TRUE(call.ReadFrame(&frame));
    EXPECT_EQ(frame.index(), i);
    EXPECT_NEAR(frame.time_seconds(), i / 30.0, 1e-9);
    const double periods =
        static_cast<double>(frame.due_unix_micros() - last_due) * 30 / 1e6;
    EXPECT_NEAR(periods, std::round(periods), 1e-4) << "frame " << i;
    EXPECT_GE(std::round(periods), 1) << "frame " << i;
    last_due = frame.due_unix_micros();
    max_lateness = std::max(max_lateness, frame.lateness_seconds());
  }
  const double elapsed = absl::ToDoubleSeconds(absl::Now() - start);
  EXPECT_NEAR(elapsed, 2.0, 0.3) << "60 frames at 30 fps";
  EXPECT_LT(max_lateness, 0.1);
  EXPECT_EQ(frame.joint_rotations_size(), 31);
}

TEST_F(ServiceTest, FastModeIsNotPaced) {
  SessionCall call(channel_);
  ASSERT_TRUE(
      call.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 300)));
  const absl::Time start = absl::Now();
  std::vector<v1::Frame> frames = ReadFrames(&call, 300);
  const double elapsed = absl::ToDoubleSeconds(absl::Now() - start);
  ASSERT_EQ(frames.size(), 300u);
  EXPECT_LT(elapsed, 5.0) << "300 frames take 10 s in real time";
  EXPECT_EQ(frames.back().lateness_seconds(), 0);
  // The frame limit ends the call with OK.
  EXPECT_TRUE(call.Finish().ok());
}

TEST_F(ServiceTest, TwoSessionsWithTheSameSeedGetIdenticalFrames) {
  SessionCall a(channel_), b(channel_);
  ASSERT_TRUE(
      a.Write(OpenRequest("sadwalk", v1::PACING_AS_FAST_AS_READ, 60, 11)));
  ASSERT_TRUE(
      b.Write(OpenRequest("sadwalk", v1::PACING_AS_FAST_AS_READ, 60, 11)));
  std::vector<v1::Frame> fa = ReadFrames(&a, 60), fb = ReadFrames(&b, 60);
  ASSERT_EQ(fa.size(), 60u);
  ASSERT_EQ(fb.size(), 60u);
  for (int i = 0; i < 60; ++i) {
    EXPECT_EQ(fa[i].SerializeAsString(), fb[i].SerializeAsString())
        << "frame " << i;
  }
  EXPECT_TRUE(a.Finish().ok());
  EXPECT_TRUE(b.Finish().ok());
  // A different seed gives different motion.
  SessionCall c(channel_);
  ASSERT_TRUE(
      c.Write(OpenRequest("sadwalk", v1::PACING_AS_FAST_AS_READ, 60, 12)));
  std::vector<v1::Frame> fc = ReadFrames(&c, 60);
  ASSERT_EQ(fc.size(), 60u);
  EXPECT_FALSE(SameMotion(fa[59], fc[59]));
}

TEST_F(ServiceTest, StyleUpdateChangesTheOutputFromTheNextFrame) {
  constexpr int kFrames = 300;
  SessionCall updated(channel_), reference(channel_);
  ASSERT_TRUE(
      updated.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ, kFrames)));
  ASSERT_TRUE(reference.Write(
      OpenRequest("march", v1::PACING_AS_FAST_AS_READ, kFrames)));
  std::vector<v1::SessionEvent> events;
  std::vector<v1::Frame> a = ReadFrames(&updated, 10, &events);
  ASSERT_TRUE(updated.Write(StyleRequest("quickwalk")));
  std::vector<v1::Frame> rest = ReadFrames(&updated, kFrames - 10, &events);
  a.insert(a.end(), rest.begin(), rest.end());
  std::vector<v1::Frame> b = ReadFrames(&reference, kFrames);
  ASSERT_EQ(a.size(), static_cast<size_t>(kFrames));
  ASSERT_EQ(b.size(), static_cast<size_t>(kFrames));

  uint64_t from = 0;
  int updates = 0;
  for (const v1::SessionEvent& event : events) {
    if (event.kind() == v1::SessionEvent::KIND_STYLE_UPDATED) {
      from = event.frame_index();
      ++updates;
    }
  }
  ASSERT_EQ(updates, 1);
  ASSERT_GE(from, 10u);
  ASSERT_LT(from + 5, static_cast<uint64_t>(kFrames));
  for (uint64_t i = 0; i < from; ++i) {
    ASSERT_TRUE(SameMotion(a[i], b[i]))
        << "frame " << i << " before the update";
    EXPECT_FLOAT_EQ(WeightOf(a[i], "march"), 1.0f);
  }
  for (uint64_t i = from; i < static_cast<uint64_t>(kFrames); ++i) {
    ASSERT_EQ(a[i].style_size(), 1) << "frame " << i;
    EXPECT_FLOAT_EQ(WeightOf(a[i], "quickwalk"), 1.0f) << "frame " << i;
  }
  EXPECT_FALSE(SameMotion(a[from], b[from]))
      << "the update applies to frame " << from;
  EXPECT_FALSE(SameMotion(a[from + 5], b[from + 5]));
  EXPECT_TRUE(updated.Finish().ok());
  EXPECT_TRUE(reference.Finish().ok());
}

TEST_F(ServiceTest, ARampMovesTheWeightsInEffectMonotonically) {
  SessionCall call(channel_);
  ASSERT_TRUE(
      call.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 200)));
  std::vector<v1::SessionEvent> events;
  std::vector<v1::Frame> frames = ReadFrames(&call, 5, &events);
  ASSERT_TRUE(call.Write(StyleRequest("quickwalk", 1.0f)));  // 30 frames
  std::vector<v1::Frame> rest = ReadFrames(&call, 195, &events);
  frames.insert(frames.end(), rest.begin(), rest.end());
  ASSERT_EQ(frames.size(), 200u);
  float last_march = 1, last_quick = 0;
  int moving = 0;
  for (const v1::Frame& frame : frames) {
    const float march = WeightOf(frame, "march"),
                quick = WeightOf(frame, "quickwalk");
    EXPECT_LE(march, last_march + 1e-6f) << "frame " << frame.index();
    EXPECT_GE(quick, last_quick - 1e-6f) << "frame " << frame.index();
    EXPECT_NEAR(march + quick, 1.0f, 1e-5f);
    moving += march > 0 && march < 1;
    last_march = march;
    last_quick = quick;
  }
  EXPECT_GE(moving, 25);  // about 30 frames in between
  EXPECT_FLOAT_EQ(last_quick, 1.0f);
  EXPECT_TRUE(call.Finish().ok());
}

// A timed update applies from its frame whenever it was sent: two sessions
// with one seed, one sending it at once and one after reading 10 frames (in
// real time, so the server is a few frames ahead of the reader, not done),
// stream the same frames, which switch style exactly at that frame.
TEST_F(ServiceTest, ATimedStyleUpdateAppliesAtItsFrameWheneverItWasSent) {
  constexpr int kFrames = 45, kAt = 30;
  SessionCall early(channel_), late(channel_);
  ASSERT_TRUE(early.Write(OpenRequest("march", v1::PACING_REAL_TIME, kFrames)));
  ASSERT_TRUE(early.Write(TimedStyleRequest("quickwalk", kAt)));
  ASSERT_TRUE(late.Write(OpenRequest("march", v1::PACING_REAL_TIME, kFrames)));
  std::vector<v1::SessionEvent> early_events, late_events;
  std::vector<v1::Frame> b = ReadFrames(&late, 10, &late_events);
  ASSERT_TRUE(late.Write(TimedStyleRequest("quickwalk", kAt)));
  std::vector<v1::Frame> rest = ReadFrames(&late, kFrames - 10, &late_events);
  b.insert(b.end(), rest.begin(), rest.end());
  std::vector<v1::Frame> a = ReadFrames(&early, kFrames, &early_events);
  ASSERT_EQ(a.size(), static_cast<size_t>(kFrames));
  ASSERT_EQ(b.size(), static_cast<size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) {
    EXPECT_TRUE(SameMotion(a[i], b[i])) << "frame " << i;
    for (const v1::Frame* frame : {&a[i], &b[i]}) {
      EXPECT_FLOAT_EQ(WeightOf(*frame, i < kAt ? "march" : "quickwalk"), 1.0f)
          << "frame " << i;
    }
  }
  for (const auto* events : {&early_events, &late_events}) {
    int updates = 0;
    for (const v1::SessionEvent& event : *events) {
      if (event.kind() != v1::SessionEvent::KIND_STYLE_UPDATED) continue;
      ++updates;
      EXPECT_EQ(event.frame_index(), static_cast<uint64_t>(kAt));
      EXPECT_TRUE(absl::StrContains(event.message(), "(timed)"))
          << event.message();
    }
    EXPECT_EQ(updates, 1);
  }
  EXPECT_TRUE(early.Finish().ok());
  EXPECT_TRUE(late.Finish().ok());
}

// Timed updates for one frame apply in the order sent (the last wins), and a
// timed update for a frame already generated applies from the next one
// without cancelling those still waiting.
TEST_F(ServiceTest, TimedUpdatesKeepTheirOrderAndAPastFrameMeansTheNext) {
  constexpr int kFrames = 50;
  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_REAL_TIME, kFrames)));
  std::vector<v1::SessionEvent> events;
  std::vector<v1::Frame> frames = ReadFrames(&call, 10, &events);
  ASSERT_TRUE(call.Write(TimedStyleRequest("sadwalk", 40)));
  ASSERT_TRUE(call.Write(TimedStyleRequest("quickwalk", 40)));
  ASSERT_TRUE(call.Write(TimedStyleRequest("shywalk", 5)));  // past: next
  std::vector<v1::Frame> rest = ReadFrames(&call, kFrames - 10, &events);
  frames.insert(frames.end(), rest.begin(), rest.end());
  ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames));
  const uint64_t shy_from = UpdateAppliesFrom(events, "shywalk");
  ASSERT_GE(shy_from, 10u);
  ASSERT_LT(shy_from, 40u);
  for (int i = 0; i < kFrames; ++i) {
    const char* expected = i < static_cast<int>(shy_from) ? "march"
                           : i < 40                       ? "shywalk"
                                                          : "quickwalk";
    EXPECT_FLOAT_EQ(WeightOf(frames[i], expected), 1.0f) << "frame " << i;
  }
  EXPECT_TRUE(call.Finish().ok());
}

// An untimed update that arrives while a timed one waits for the very next
// frame was sent later, so it wins that frame; one that lands earlier applies
// until the timed one's frame. (Which case happens depends on when the untimed
// update arrives; it is sent half a period after frame 8 is read, when frame
// 12 is usually the next to be generated: 3 frames of lookahead.)
TEST_F(ServiceTest, AnUntimedUpdateAfterATimedOneForTheSameFrameWins) {
  constexpr int kFrames = 40;
  constexpr uint64_t kTimed = 12;
  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_REAL_TIME, kFrames)));
  std::vector<v1::SessionEvent> events;
  std::vector<v1::Frame> frames = ReadFrames(&call, 6, &events);
  ASSERT_TRUE(call.Write(TimedStyleRequest("sadwalk", kTimed)));
  std::vector<v1::Frame> more = ReadFrames(&call, 3, &events);  // frames 6-8
  frames.insert(frames.end(), more.begin(), more.end());
  absl::SleepFor(absl::Milliseconds(15));
  ASSERT_TRUE(call.Write(StyleRequest("quickwalk")));
  more = ReadFrames(&call, kFrames, &events);
  frames.insert(frames.end(), more.begin(), more.end());
  ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames));
  const uint64_t untimed_from = UpdateAppliesFrom(events, "quickwalk");
  ASSERT_GT(untimed_from, 8u);
  for (uint64_t i = 0; i < static_cast<uint64_t>(kFrames); ++i) {
    const char* expected = "march";
    if (untimed_from >= kTimed) {
      if (i >= untimed_from) {
        expected = "quickwalk";
      } else if (i >= kTimed) {
        expected = "sadwalk";
      }
    } else if (i >= kTimed) {
      expected = "sadwalk";
    } else if (i >= untimed_from) {
      expected = "quickwalk";
    }
    EXPECT_FLOAT_EQ(WeightOf(frames[i], expected), 1.0f)
        << "frame " << i << "; the untimed update applied from frame "
        << untimed_from;
  }
  EXPECT_TRUE(call.Finish().ok());
}

TEST_F(ServiceTest, HalfCloseKeepsStreamingUntilTheLimit) {
  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 20)));
  ASSERT_TRUE(call.WritesDone());
  EXPECT_EQ(ReadFrames(&call, 100).size(), 20u);
  EXPECT_TRUE(call.Finish().ok());
}

TEST_F(ServiceTest, PauseResumeAndCloseControlTheSession) {
  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  std::vector<v1::SessionEvent> events;
  ASSERT_EQ(ReadFrames(&call, 3, &events).size(), 3u);
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_PAUSE)));
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_RESUME)));
  std::vector<v1::Frame> after = ReadFrames(&call, 3, &events);
  ASSERT_EQ(after.size(), 3u);
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_CLOSE)));
  std::vector<v1::SessionResponse> rest;
  EXPECT_TRUE(call.Finish(&rest).ok());
  // With lookahead (the server's default) the events follow the frames
  // generated before the commands, so some may come after the frames read.
  for (const v1::SessionResponse& response : rest) {
    if (response.has_event()) events.push_back(response.event());
  }
  int paused = 0, resumed = 0;
  for (const v1::SessionEvent& event : events) {
    paused += event.kind() == v1::SessionEvent::KIND_PAUSED;
    resumed += event.kind() == v1::SessionEvent::KIND_RESUMED;
  }
  EXPECT_EQ(paused, 1);
  EXPECT_EQ(resumed, 1);
  // Frames stay consecutive across the pause.
  for (size_t i = 1; i < after.size(); ++i) {
    EXPECT_EQ(after[i].index(), after[i - 1].index() + 1);
  }
}

// CLOSE promises OK after the queued frames; nothing the client sends after it,
// valid or not, takes that back or cuts the frames short.
TEST_F(ServiceTest, MessagesAfterCloseAreIgnored) {
  v1::SessionRequest nan_style = StyleRequest("quickwalk", 1);
  nan_style.mutable_style()->mutable_style(0)->set_weight(
      std::numeric_limits<float>::quiet_NaN());
  int read = 0;
  const grpc::Status status = RawSessionStatus(
      channel_.get(),
      {OpenRequest("march", v1::PACING_REAL_TIME).SerializeAsString(),
       ControlRequest(v1::Control::ACTION_CLOSE).SerializeAsString(),
       v1::SessionRequest().SerializeAsString(),  // sets nothing
       nan_style.SerializeAsString(),
       OpenRequest().SerializeAsString(),  // a second open
       std::string("\xff\xff\xff")},       // does not parse
      &read);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_GE(read, 1);  // `started`, then the frames queued before the close
}

TEST_F(ServiceTest, CancelAndDisconnectFreeTheSessions) {
  auto a = std::make_unique<SessionCall>(channel_);
  auto b =
      std::make_unique<SessionCall>(channel_, absl::Seconds(1));  // deadline
  auto other_channel = Connect(server_->port());
  auto c = std::make_unique<SessionCall>(other_channel);
  for (SessionCall* call : {a.get(), b.get(), c.get()}) {
    ASSERT_TRUE(call->Write(OpenRequest("march", v1::PACING_REAL_TIME)));
    v1::Frame frame;
    ASSERT_TRUE(call->ReadFrame(&frame));
  }
  EXPECT_EQ(server_->service().active_sessions(), 3);
  a->Cancel();  // explicit cancel
  EXPECT_EQ(a->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // b's deadline passes without the client doing anything.
  EXPECT_EQ(b->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  c.reset();  // the client goes away without finishing
  other_channel.reset();
  EXPECT_TRUE(WaitFor([] { return server_->service().active_sessions() == 0; },
                      absl::Seconds(3)));
}

TEST_F(ServiceTest, BadRequestsGetTheirStatusCodes) {
  struct Case {
    std::string name;
    std::vector<v1::SessionRequest> requests;
    grpc::StatusCode code;
    std::string field;  // the message names it
  };
  std::vector<Case> cases;
  auto open = [](const std::function<void(v1::OpenSession*)>& edit) {
    v1::SessionRequest request = OpenRequest();
    edit(request.mutable_open());
    return request;
  };
  auto weights = [&](std::vector<v1::StyleWeight> style) {
    return open([style](v1::OpenSession* o) {
      o->clear_style();
      for (const v1::StyleWeight& w : style) *o->add_style() = w;
    });
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  cases.push_back({"unknown model",
                   {open([](v1::OpenSession* o) { o->set_model_id("nope"); })},
                   grpc::StatusCode::NOT_FOUND,
                   "open.model_id"});
  cases.push_back({"unknown style",
                   {weights({Weight("moonwalk", 1)})},
                   grpc::StatusCode::NOT_FOUND,
                   "open.style"});
  cases.push_back({"negative weight",
                   {weights({Weight("march", -1)})},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.style"});
  cases.push_back({"NaN weight",
                   {weights({Weight("march", nan)})},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.style"});
  cases.push_back({"infinite weight",
                   {weights({Weight("march", inf)})},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.style"});
  cases.push_back({"all zero",
                   {weights({Weight("march", 0), Weight("sadwalk", 0)})},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.style"});
  cases.push_back({"no style",
                   {weights({})},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.style"});
  cases.push_back({"style twice",
                   {weights({Weight("march", 1), Weight("march", 1)})},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.style"});
  cases.push_back({"unsupported mode",
                   {open([](v1::OpenSession* o) {
                     o->set_mode(static_cast<v1::InterpolationMode>(7));
                   })},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.mode"});
  cases.push_back({"bad pacing",
                   {open([](v1::OpenSession* o) {
                     o->set_pacing(static_cast<v1::Pacing>(9));
                   })},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.pacing"});
  cases.push_back({"bad coordinates",
                   {open([](v1::OpenSession* o) {
                     o->set_coordinates(static_cast<v1::CoordinateSystem>(9));
                   })},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.coordinates"});
  cases.push_back(
      {"negative gibbs",
       {open([](v1::OpenSession* o) { o->set_gibbs_iterations(-1); })},
       grpc::StatusCode::INVALID_ARGUMENT,
       "open.gibbs_iterations"});
  // Streaming sessions are capped below what a bake may ask for.
  cases.push_back(
      {"gibbs over the session limit",
       {open([](v1::OpenSession* o) { o->set_gibbs_iterations(301); })},
       grpc::StatusCode::OUT_OF_RANGE,
       "--max_session_gibbs_iterations"});
  // Above Bake's limit too: still the session limit that applies.
  cases.push_back({"gibbs over every limit",
                   {open([](v1::OpenSession* o) {
                     o->set_gibbs_iterations(
                         std::numeric_limits<int32_t>::max());
                   })},
                   grpc::StatusCode::OUT_OF_RANGE,
                   "--max_session_gibbs_iterations"});
  cases.push_back(
      {"unknown seed clip",
       {open([](v1::OpenSession* o) { o->mutable_seed()->set_clip("nope"); })},
       grpc::StatusCode::NOT_FOUND,
       "open.seed.clip"});
  cases.push_back({"seed offset out of range",
                   {open([](v1::OpenSession* o) {
                     o->mutable_seed()->set_offset(1000000);
                   })},
                   grpc::StatusCode::OUT_OF_RANGE,
                   "open.seed.offset"});
  cases.push_back({"short seed frames",
                   {open([](v1::OpenSession* o) {
                     o->mutable_seed()->add_frames()->add_channels(0);
                   })},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.seed.frames"});
  cases.push_back({"continue_frames without seed frames",
                   {open([](v1::OpenSession* o) {
                     o->mutable_seed()->set_continue_frames(true);
                   })},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "open.seed.continue_frames goes on from open.seed.frames"});
  // Seed frames from an engine: enough of them, but the wrong layout or values.
  {
    auto stub = v1::AnimationService::NewStub(channel_);
    grpc::ClientContext context;
    v1::DescribeModelRequest describe;
    describe.set_model_id("default_hfcrbm");
    v1::ModelInfo info;
    ASSERT_TRUE(stub->DescribeModel(&context, describe, &info).ok());
    const int frames = info.seed_frames();
    const int width = 3 + 3 * info.skeleton().joints_size();
    auto seed = [=](int channels, const std::function<float(int, int)>& value) {
      return [=](v1::OpenSession* o) {
        for (int t = 0; t < frames; ++t) {
          v1::PoseFrame* pose = o->mutable_seed()->add_frames();
          for (int c = 0; c < channels; ++c) pose->add_channels(value(t, c));
        }
      };
    };
    cases.push_back(
        {"seed frames of the wrong width",
         {open(seed(width - 3, [](int, int) { return 0.1f; }))},
         grpc::StatusCode::INVALID_ARGUMENT,
         absl::StrCat("open.seed.frames[0].channels has ", width - 3,
                      " values; model 'default_hfcrbm' needs ", width)});
    cases.push_back({"NaN in the seed frames",
                     {open(seed(width,
                                [nan](int t, int c) {
                                  return t == 3 && c == 7 ? nan : 0.1f;
                                }))},
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "open.seed.frames[3].channels[7] is not finite"});
    // Finite, but a root that jumps by 1e38 m a frame: its velocity overflows.
    cases.push_back({"seed frames whose features overflow",
                     {open(seed(width,
                                [](int t, int c) {
                                  return c == 0 ? (t % 2 ? 3e38f : -3e38f)
                                                : 0.1f;
                                }))},
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "open.seed.frames give non-finite model features"});
  }
  cases.push_back({"update before open",
                   {StyleRequest("march")},
                   grpc::StatusCode::FAILED_PRECONDITION,
                   "style"});
  cases.push_back({"control before open",
                   {ControlRequest(v1::Control::ACTION_PAUSE)},
                   grpc::StatusCode::FAILED_PRECONDITION,
                   "control"});
  cases.push_back({"second open",
                   {OpenRequest(), OpenRequest()},
                   grpc::StatusCode::FAILED_PRECONDITION,
                   "open"});
  cases.push_back({"empty request",
                   {v1::SessionRequest()},
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "request"});
  cases.push_back({"unknown style in an update",
                   {OpenRequest(), StyleRequest("moonwalk")},
                   grpc::StatusCode::NOT_FOUND,
                   "style.style"});
  {
    v1::SessionRequest update = StyleRequest("quickwalk");
    update.mutable_style()->set_transition_seconds(-1);
    cases.push_back({"negative transition",
                     {OpenRequest(), update},
                     grpc::StatusCode::INVALID_ARGUMENT,
                     "style.transition_seconds"});
  }
  cases.push_back({"timed update at the frame limit",
                   {OpenRequest("march", v1::PACING_REAL_TIME, 60),
                    TimedStyleRequest("quickwalk", 60)},
                   grpc::StatusCode::OUT_OF_RANGE,
                   "style.at_frame: frame 60 is at or past the session's frame "
                   "limit of 60"});
  {
    std::vector<v1::SessionRequest> requests = {
        OpenRequest("march", v1::PACING_REAL_TIME)};
    for (int i = 0; i <= Session::kMaxTimedStyleUpdates; ++i)
      requests.push_back(
          TimedStyleRequest(i % 2 ? "march" : "quickwalk", 1000 + i));
    cases.push_back({"too many timed updates waiting", requests,
                     grpc::StatusCode::RESOURCE_EXHAUSTED,
                     "16 timed style updates are already waiting"});
  }
  cases.push_back(
      {"bad control action",
       {OpenRequest(), ControlRequest(static_cast<v1::Control::Action>(0))},
       grpc::StatusCode::INVALID_ARGUMENT,
       "control.action"});
  {
    // Over the server's 1 MiB receive limit.
    v1::SessionRequest big = OpenRequest();
    for (int t = 0; t < 3000; ++t) {
      v1::PoseFrame* frame = big.mutable_open()->mutable_seed()->add_frames();
      for (int c = 0; c < 96; ++c) frame->add_channels(0.5f);
    }
    cases.push_back(
        {"oversized message", {big}, grpc::StatusCode::RESOURCE_EXHAUSTED, ""});
  }
  // A 100 KB name is echoed cut short, not as a transport error about
  // metadata size.
  cases.push_back({"very long model name",
                   {open([](v1::OpenSession* o) {
                     o->set_model_id(std::string(100000, 'x'));
                   })},
                   grpc::StatusCode::NOT_FOUND,
                   "more bytes)"});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const grpc::Status status = CallStatus(c.requests);
    EXPECT_EQ(status.error_code(), c.code) << status.error_message();
    EXPECT_TRUE(absl::StrContains(status.error_message(), c.field))
        << "'" << status.error_message() << "' should name " << c.field;
    EXPECT_LE(status.error_message().size(), 1100u);
  }
  // The closed-before-open stream.
  SessionCall call(channel_, absl::Seconds(5));
  ASSERT_TRUE(call.WritesDone());
  EXPECT_EQ(call.Finish().error_code(), grpc::StatusCode::FAILED_PRECONDITION);
}

// gRPC's typed callback API reports a message that does not parse as a failed
// read, like a half-close; the raw Session method tells them apart, so a
// corrupt message is an error and never passes for a half-close.
TEST_F(ServiceTest, AMessageThatDoesNotParseIsInvalidArgument) {
  // A truncated tag, and field 1 (`open`) claiming 5 bytes and holding 1.
  for (const std::string& garbage :
       {std::string("\xff\xff\xff"), std::string("\x0a\x05\x01", 3)}) {
    SCOPED_TRACE(absl::CEscape(garbage));
    int read = 0;
    grpc::Status status = RawSessionStatus(channel_.get(), {garbage}, &read);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << status.error_message();
    EXPECT_TRUE(absl::StrContains(status.error_message(),
                                  "does not parse as a "
                                  "stylemotion.v1.SessionRequest"))
        << status.error_message();
    EXPECT_EQ(read, 0);

    // After a good `open` with no frame limit: a half-close would keep the
    // stream going until the server's maximum; the corrupt update ends it.
    const std::string open =
        OpenRequest("march", v1::PACING_REAL_TIME).SerializeAsString();
    status = RawSessionStatus(channel_.get(), {open, garbage}, &read);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << status.error_message();
    EXPECT_TRUE(absl::StrContains(status.error_message(), "does not parse"))
        << status.error_message();
  }
  // Well-formed raw bytes still work: the wire format is the proto's.
  int read = 0;
  const grpc::Status status = RawSessionStatus(
      channel_.get(),
      {OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 5).SerializeAsString()},
      &read);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(read, 6);  // `started`, then 5 frames
}

// The unary methods too: a request that does not parse is INVALID_ARGUMENT
// naming the message type (gRPC's typed callback API answers UNIMPLEMENTED with
// no message, as if the method did not exist).
TEST_F(ServiceTest, AUnaryRequestThatDoesNotParseIsInvalidArgument) {
  for (const char* method : {"ListModels", "DescribeModel", "Bake"}) {
    SCOPED_TRACE(method);
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
    // RpcMethod keeps the pointer: the path must outlive the call.
    const std::string path =
        absl::StrCat("/stylemotion.v1.AnimationService/", method);
    const grpc::internal::RpcMethod rpc(path.c_str(),
                                        grpc::internal::RpcMethod::NORMAL_RPC);
    grpc::Slice slice(std::string("\xff\xff\xff"));
    const grpc::ByteBuffer request(&slice, 1);
    grpc::ByteBuffer response;
    const grpc::Status status =
        grpc::internal::BlockingUnaryCall<grpc::ByteBuffer, grpc::ByteBuffer>(
            channel_.get(), rpc, &context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << status.error_message();
    EXPECT_TRUE(absl::StrContains(status.error_message(), "does not parse"))
        << status.error_message();
  }
}

TEST_F(ServiceTest, SeedFramesFromTheClientAreAccepted) {
  // Record some motion with exp maps, then seed a new session with it.
  SessionCall source(channel_);
  v1::SessionRequest open =
      OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 40);
  open.mutable_open()->set_include_exp_map(true);
  ASSERT_TRUE(source.Write(open));
  std::vector<v1::Frame> frames = ReadFrames(&source, 40);
  ASSERT_EQ(frames.size(), 40u);
  EXPECT_TRUE(source.Finish().ok());
  v1::SessionRequest seeded =
      OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 10);
  for (const v1::Frame& frame : frames) {
    v1::PoseFrame* pose = seeded.mutable_open()->mutable_seed()->add_frames();
    *pose->mutable_channels() = frame.exp_map();
  }
  SessionCall call(channel_);
  ASSERT_TRUE(call.Write(seeded));
  EXPECT_EQ(ReadFrames(&call, 10).size(), 10u);
  EXPECT_TRUE(call.Finish().ok());
}

TEST_F(ServiceTest, BakeReturnsTheWholeClipWithItsSchedule) {
  auto stub = v1::AnimationService::NewStub(channel_);
  v1::BakeRequest request;
  request.set_model_id("default_fcrbm");
  request.set_mode(v1::INTERPOLATION_MODE_STYLE_LABEL);
  v1::StyleKey* first = request.add_schedule();
  *first->add_style() = Weight("march", 1);
  v1::StyleKey* second = request.add_schedule();
  second->set_time_seconds(1.0);
  *second->add_style() = Weight("quickwalk", 1);
  request.set_duration_seconds(2.0);
  request.set_gibbs_iterations(10);
  request.mutable_rng_seed()->set_value(5);
  request.set_coordinates(v1::COORDINATE_SYSTEM_UNREAL);
  v1::BakeResponse response;
  const grpc::Status status =
      BakeWithin(*stub, request, absl::Seconds(20), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.frames_size(), 60);
  EXPECT_EQ(response.rng_seed(), 5u);
  EXPECT_EQ(response.skeleton().coordinates(), v1::COORDINATE_SYSTEM_UNREAL);
  EXPECT_FLOAT_EQ(WeightOf(response.frames(29), "march"), 1.0f);
  EXPECT_FLOAT_EQ(WeightOf(response.frames(30), "quickwalk"), 1.0f);

  // A key far beyond the clip never fires (its frame number is clamped, not
  // overflowed into a negative one).
  {
    v1::BakeRequest late = request;
    late.mutable_schedule(1)->set_time_seconds(1e18);
    v1::BakeResponse late_response;
    ASSERT_TRUE(
        BakeWithin(*stub, late, absl::Seconds(20), &late_response).ok());
    ASSERT_EQ(late_response.frames_size(), 60);
    EXPECT_FLOAT_EQ(WeightOf(late_response.frames(59), "march"), 1.0f);
  }
  // Frames after the first can be larger than the first (here they carry all
  // eight style weights): a clip that the estimate from frame 0 lets through
  // but that is over the message limit is refused by its exact size, with the
  // server's message rather than gRPC's.
  {
    v1::BakeRequest wide = request;
    wide.set_gibbs_iterations(1);
    wide.mutable_schedule(1)->set_time_seconds(1.0 / 30);
    wide.mutable_schedule(1)->set_transition_seconds(0);
    wide.mutable_schedule(1)->clear_style();
    for (const char* style :
         {"march", "quickwalk", "slowwalk", "sadwalk", "sexywalk", "machowalk",
          "shywalk", "normalwalk"}) {
      *wide.mutable_schedule(1)->add_style() = Weight(style, 1);
    }
    wide.set_duration_seconds(1.0);
    v1::BakeResponse probe;
    ASSERT_TRUE(BakeWithin(*stub, wide, absl::Seconds(20), &probe).ok());
    const double first = probe.frames(0).ByteSizeLong() + 8;
    const double later = probe.frames(29).ByteSizeLong() + 3;
    v1::BakeResponse header = probe;
    header.clear_frames();
    const double limit = 1 << 20;  // the suite's --max_message_bytes
    const int frames =
        static_cast<int>((limit - header.ByteSizeLong()) / first) - 30;
    ASSERT_GT(header.ByteSizeLong() + later * frames, limit + 4096)
        << "frames too alike to test";
    wide.set_duration_seconds(frames / 30.0);
    v1::BakeResponse wide_response;
    const grpc::Status s =
        BakeWithin(*stub, wide, absl::Seconds(60), &wide_response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(absl::StrContains(s.error_message(), "the baked clip is"))
        << s.error_message();
  }
  // Bakes may run longer chains than streaming sessions.
  {
    v1::BakeRequest long_chains = request;
    long_chains.set_duration_seconds(0.2);
    long_chains.set_gibbs_iterations(1000);
    v1::BakeResponse long_response;
    const grpc::Status s =
        BakeWithin(*stub, long_chains, absl::Seconds(20), &long_response);
    ASSERT_TRUE(s.ok()) << s.error_message();
    EXPECT_EQ(long_response.frames_size(), 6);
  }

  // Bad bakes.
  for (auto [edit, code, field] :
       std::vector<std::tuple<std::function<void(v1::BakeRequest*)>,
                              grpc::StatusCode, std::string>>{
           {[](v1::BakeRequest* r) { r->set_duration_seconds(0); },
            grpc::StatusCode::INVALID_ARGUMENT, "duration_seconds"},
           {[](v1::BakeRequest* r) { r->set_duration_seconds(1e9); },
            grpc::StatusCode::OUT_OF_RANGE, "duration_seconds"},
           {[](v1::BakeRequest* r) { r->set_model_id("nope"); },
            grpc::StatusCode::NOT_FOUND, "model_id"},
           {[](v1::BakeRequest* r) {
              r->mutable_schedule(0)->set_time_seconds(0.5);
            },
            grpc::StatusCode::INVALID_ARGUMENT, "schedule[0].time_seconds"},
           {[](v1::BakeRequest* r) { r->clear_schedule(); },
            grpc::StatusCode::INVALID_ARGUMENT, "schedule"},
           {[](v1::BakeRequest* r) { r->mutable_schedule(1)->clear_style(); },
            grpc::StatusCode::INVALID_ARGUMENT, "schedule[1].style"},
           {[](v1::BakeRequest* r) {
              r->mutable_schedule(1)->set_time_seconds(
                  std::numeric_limits<double>::quiet_NaN());
            },
            grpc::StatusCode::INVALID_ARGUMENT,
            "schedule[1].time_seconds = nan; must be finite and >= 0"},
           {[](v1::BakeRequest* r) {
              r->mutable_schedule(1)->set_time_seconds(0);
            },
            grpc::StatusCode::INVALID_ARGUMENT,
            "schedule[1].time_seconds = 0; keys must be in increasing time "
            "order (previous 0)"},
           {[](v1::BakeRequest* r) {
              r->mutable_schedule(1)->set_transition_seconds(-2);
            },
            grpc::StatusCode::INVALID_ARGUMENT,
            "schedule[1].transition_seconds"},
           {[](v1::BakeRequest* r) { r->set_gibbs_iterations(-5); },
            grpc::StatusCode::INVALID_ARGUMENT, "gibbs_iterations"},
           {[](v1::BakeRequest* r) {
              r->mutable_seed()->add_frames()->add_channels(0);
            },
            grpc::StatusCode::INVALID_ARGUMENT, "seed.frames"},
           {[](v1::BakeRequest* r) {
              r->set_raw_motion(true);
              r->set_hold_planted_feet(true);
            },
            grpc::StatusCode::INVALID_ARGUMENT, "hold_planted_feet"},
       }) {
    v1::BakeRequest bad = request;
    edit(&bad);
    v1::BakeResponse ignored;
    const grpc::Status s = BakeWithin(*stub, bad, absl::Seconds(5), &ignored);
    EXPECT_EQ(s.error_code(), code) << field << ": " << s.error_message();
    EXPECT_TRUE(absl::StrContains(s.error_message(), field))
        << s.error_message();
  }
}

TEST_F(ServiceTest, HealthServiceAnswersServing) {
  auto stub = grpc::health::v1::Health::NewStub(channel_);
  for (const std::string service : {"", "stylemotion.v1.AnimationService"}) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    ASSERT_TRUE(stub->Check(&context, request, &response).ok()) << service;
    EXPECT_EQ(response.status(),
              grpc::health::v1::HealthCheckResponse::SERVING);
  }
}

TEST_F(ServiceTest, ReflectionListsTheService) {
  namespace reflection = ::stylemotion::testing::reflection;
  const grpc::internal::RpcMethod method(
      "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
      grpc::internal::RpcMethod::BIDI_STREAMING);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
  std::unique_ptr<
      grpc::ClientReaderWriter<reflection::ServerReflectionRequest,
                               reflection::ServerReflectionResponse>>
      stream(grpc::internal::ClientReaderWriterFactory<
             reflection::ServerReflectionRequest,
             reflection::ServerReflectionResponse>::Create(channel_.get(),
                                                           method, &context));
  reflection::ServerReflectionRequest request;
  request.set_list_services("");
  ASSERT_TRUE(stream->Write(request));
  stream->WritesDone();
  reflection::ServerReflectionResponse response;
  ASSERT_TRUE(stream->Read(&response));
  std::vector<std::string> names;
  for (const auto& service : response.list_services_response().service()) {
    names.push_back(service.name());
  }
  EXPECT_NE(
      std::find(names.begin(), names.end(), "stylemotion.v1.AnimationService"),
      names.end());
  while (stream->Read(&response)) {
  }
  EXPECT_TRUE(stream->Finish().ok());
}

TEST(ServiceLimits, MaxSessionsHolds) {
  ServerOptions options;
  options.max_sessions = 2;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto channel = Connect(server->port());
  auto a = std::make_unique<SessionCall>(channel);
  SessionCall b(channel);
  for (SessionCall* call : {a.get(), &b}) {
    ASSERT_TRUE(call->Write(OpenRequest("march", v1::PACING_REAL_TIME)));
    v1::Frame frame;
    ASSERT_TRUE(call->ReadFrame(&frame));
  }
  {
    SessionCall refused(channel, absl::Seconds(5));
    ASSERT_TRUE(refused.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
    const grpc::Status status = refused.Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(absl::StrContains(status.error_message(), "max_sessions"))
        << status.error_message();
  }
  EXPECT_EQ(server->service().active_sessions(), 2);
  a.reset();  // frees a slot
  ASSERT_TRUE(
      WaitFor([&] { return server->service().active_sessions() == 1; }));
  SessionCall c(channel);
  ASSERT_TRUE(c.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  v1::Frame frame;
  EXPECT_TRUE(c.ReadFrame(&frame));
}

std::unique_ptr<AnimationServer> StartServerWithIdleTimeout(double seconds) {
  ServerOptions options;
  options.idle_timeout_seconds = seconds;
  return StartServer(options);
}

// One bake worker with its queue of two: a fourth concurrent bake is refused at
// once, and a shutdown ends the running and the queued ones with UNAVAILABLE
// rather than waiting for them.
TEST(ServiceLimits, BakesBeyondTheWorkersAndTheQueueAreRefused) {
  ServerOptions options;
  options.worker_threads = 1;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = v1::AnimationService::NewStub(Connect(server->port()));
  std::vector<std::unique_ptr<AsyncBake>> calls;
  for (int i = 0; i < 4; ++i) {
    calls.push_back(std::make_unique<AsyncBake>());
    calls.back()->Start(*stub, SlowBake());
    // The worker takes the first before the others arrive (generous on a
    // loaded machine: two refusals would mean it had not).
    absl::SleepFor(absl::Milliseconds(i == 0 ? 1000 : 100));
  }
  // Exactly one of the four finds no room, whatever order they arrived in.
  const absl::Time deadline = absl::Now() + absl::Seconds(10);
  auto finished = [&] {
    int n = 0;
    for (const auto& call : calls) n += call->done.HasBeenNotified();
    return n;
  };
  while (finished() == 0 && absl::Now() < deadline) {
    absl::SleepFor(absl::Milliseconds(10));
  }
  absl::SleepFor(absl::Milliseconds(200));  // room for a wrong second one
  ASSERT_EQ(finished(), 1);
  std::vector<AsyncBake*> running;
  for (const auto& call : calls) {
    if (!call->done.HasBeenNotified()) {
      running.push_back(call.get());
      continue;
    }
    EXPECT_EQ(call->status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_TRUE(absl::StrContains(call->status.error_message(),
                                  "every bake worker (1, --worker_threads) is "
                                  "busy and 2 bakes are waiting"))
        << call->status.error_message();
  }

  const absl::Time shutdown = absl::Now();
  server.reset();
  for (AsyncBake* call : running) {
    ASSERT_TRUE(call->done.WaitForNotificationWithTimeout(absl::Seconds(10)));
    EXPECT_EQ(call->status.error_code(), grpc::StatusCode::UNAVAILABLE)
        << call->status.error_message();
  }
  EXPECT_LT(absl::Now() - shutdown, absl::Seconds(10));
}

// A client that gives up on a bake frees its worker: with one worker, a short
// bake right after a cancelled long one is served at once, not after it.
TEST(ServiceLimits, ACancelledBakeFreesItsWorker) {
  ServerOptions options;
  options.worker_threads = 1;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = v1::AnimationService::NewStub(Connect(server->port()));
  AsyncBake slow;
  slow.Start(*stub, SlowBake());
  absl::SleepFor(absl::Seconds(1));  // it is running (even on a loaded machine)
  slow.context.TryCancel();
  ASSERT_TRUE(slow.done.WaitForNotificationWithTimeout(absl::Seconds(10)));
  EXPECT_EQ(slow.status.error_code(), grpc::StatusCode::CANCELLED);

  v1::BakeRequest quick = SlowBake();
  quick.set_duration_seconds(0.5);
  quick.set_gibbs_iterations(10);
  v1::BakeResponse quick_response;
  const grpc::Status quick_status =
      BakeWithin(*stub, quick, absl::Seconds(10), &quick_response);
  ASSERT_TRUE(quick_status.ok()) << quick_status.error_message();
  EXPECT_EQ(quick_response.frames_size(), 15);
  EXPECT_TRUE(WaitFor([&] { return server->service().bakes_failed() == 1; }));
}

TEST(ServiceLimits, IdleSessionsTimeOut) {
  std::unique_ptr<AnimationServer> server = StartServerWithIdleTimeout(0.5);
  ASSERT_NE(server, nullptr);
  SessionCall call(Connect(server->port()), absl::Seconds(10));
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_PAUSE)));
  // Nothing sent, nothing to read: idle.
  const absl::Time start = absl::Now();
  const grpc::Status status = call.Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "idle_timeout_seconds"))
      << status.error_message();
  // It was paused: the message says how to keep a paused session.
  EXPECT_TRUE(absl::StrContains(status.error_message(), "send PAUSE again"))
      << status.error_message();
  EXPECT_LT(absl::Now() - start, absl::Seconds(3));
  EXPECT_TRUE(
      WaitFor([&] { return server->service().active_sessions() == 0; }));
}

// A stream that never sends `open` holds no slot, but it is not kept forever:
// --open_timeout_seconds ends it.
TEST(ServiceLimits, AStreamWithoutOpenTimesOut) {
  ServerOptions options;
  options.open_timeout_seconds = 0.5;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  SessionCall call(Connect(server->port()), absl::Seconds(10));
  const absl::Time start = absl::Now();
  const grpc::Status status = call.Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(
      absl::StrContains(status.error_message(),
                        "no `open` within 500ms (--open_timeout_seconds)"))
      << status.error_message();
  EXPECT_LT(absl::Now() - start, absl::Seconds(3));
}

// Beyond --max_streams, a Session stream is refused at once, opened or not;
// once one ends, the next is taken.
TEST(ServiceLimits, StreamsBeyondMaxStreamsAreRefused) {
  ServerOptions options;
  options.max_streams = 2;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto channel = Connect(server->port());
  auto first = std::make_unique<SessionCall>(channel, absl::Seconds(10));
  SessionCall second(channel, absl::Seconds(10));
  ASSERT_TRUE(WaitFor([&] { return server->service().streams_open() == 2; }));
  SessionCall third(channel, absl::Seconds(10));
  const grpc::Status refused = third.Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StrContains(refused.error_message(), "--max_streams"))
      << refused.error_message();
  EXPECT_EQ(server->service().streams_refused(), 1);
  first->Cancel();
  first.reset();
  ASSERT_TRUE(WaitFor([&] { return server->service().streams_open() == 1; }));
  SessionCall fourth(channel, absl::Seconds(10));
  ASSERT_TRUE(fourth.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ)));
  v1::SessionResponse response;
  ASSERT_TRUE(fourth.Read(&response));
  EXPECT_TRUE(response.has_started());
}

// Admission by headroom: once the steps are measured, a real-time session
// that would take the tick over --admission_target is refused with
// RESOURCE_EXHAUSTED and gRPC's retry pushback trailer; the admitted session
// goes on. (A target of 0.1% of the tick leaves room for nothing more.)
TEST(ServiceLimits, ASessionBeyondTheHeadroomIsRefusedWithARetryHint) {
  ServerOptions options;
  options.admission_target = 0.001;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto channel = Connect(server->port());
  SessionCall first(channel);
  v1::SessionRequest heavy = OpenRequest("march", v1::PACING_REAL_TIME);
  heavy.mutable_open()->set_gibbs_iterations(100);  // measured: cost >= 100
  ASSERT_TRUE(first.Write(heavy));
  v1::Frame frame;
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(first.ReadFrame(&frame));
  SessionCall second(channel);
  ASSERT_TRUE(second.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  const grpc::Status refused = second.Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StrContains(refused.error_message(),
                                "no headroom: the sessions' steps take"))
      << refused.error_message();
  const auto& trailers = second.context().GetServerTrailingMetadata();
  auto pushback = trailers.find("grpc-retry-pushback-ms");
  ASSERT_NE(pushback, trailers.end());
  EXPECT_EQ(std::string(pushback->second.data(), pushback->second.size()),
            "2000");
  EXPECT_EQ(server->service().stats().sessions_refused_headroom, 1);
  EXPECT_GT(server->service().stats().tick_fraction, 0);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(first.ReadFrame(&frame));
}

// Bakes likewise: with no real-time session a bake is admitted; once one
// takes the tick past the target, a bake (which would take a core from it)
// is refused with RESOURCE_EXHAUSTED and the retry trailer.
TEST(ServiceLimits, ABakeBeyondTheHeadroomIsRefusedWithARetryHint) {
  ServerOptions options;
  options.admission_target = 0.001;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto channel = Connect(server->port());
  auto stub = v1::AnimationService::NewStub(channel);
  v1::BakeRequest bake;
  bake.set_model_id("default_hfcrbm");
  *bake.add_schedule()->add_style() = Weight("march", 1);
  bake.set_duration_seconds(0.5);
  bake.set_gibbs_iterations(5);
  v1::BakeResponse response;
  ASSERT_TRUE(BakeWithin(*stub, bake, absl::Seconds(30), &response).ok());

  SessionCall session(channel);
  v1::SessionRequest heavy = OpenRequest("march", v1::PACING_REAL_TIME);
  heavy.mutable_open()->set_gibbs_iterations(100);
  ASSERT_TRUE(session.Write(heavy));
  v1::Frame frame;
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(session.ReadFrame(&frame));
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  const grpc::Status refused = stub->Bake(&context, bake, &response);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(
      absl::StrContains(refused.error_message(), "no headroom for a bake"))
      << refused.error_message();
  const auto& trailers = context.GetServerTrailingMetadata();
  auto pushback = trailers.find("grpc-retry-pushback-ms");
  ASSERT_NE(pushback, trailers.end());
  EXPECT_EQ(std::string(pushback->second.data(), pushback->second.size()),
            "2000");
  EXPECT_EQ(server->service().bakes_refused_headroom(), 1);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(session.ReadFrame(&frame));
}

TEST(ServiceLimits, ShutdownEndsStreamsWithoutOpen) {
  std::unique_ptr<AnimationServer> server = StartServer(ServerOptions());
  ASSERT_NE(server, nullptr);
  SessionCall call(Connect(server->port()), absl::Seconds(10));
  absl::SleepFor(absl::Milliseconds(300));  // the stream reaches the server
  const absl::Time start = absl::Now();
  std::thread stopper([&] { server->Shutdown(absl::Seconds(5)); });
  const grpc::Status status = call.Finish();
  stopper.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_TRUE(absl::StrContains(status.error_message(), "shutting down"))
      << status.error_message();
  // Ended at once, not after the 5 s grace period.
  EXPECT_LT(absl::Now() - start, absl::Seconds(3));
}

TEST(ServiceLimits, APausedSessionStaysWhileItsClientSendsPause) {
  std::unique_ptr<AnimationServer> server = StartServerWithIdleTimeout(0.5);
  ASSERT_NE(server, nullptr);
  SessionCall call(Connect(server->port()), absl::Seconds(10));
  ASSERT_TRUE(call.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_PAUSE)));
  // Three idle timeouts long, with a PAUSE every 0.15 s.
  for (int i = 0; i < 10; ++i) {
    absl::SleepFor(absl::Milliseconds(150));
    ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_PAUSE)));
  }
  EXPECT_EQ(server->service().active_sessions(), 1);
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_CLOSE)));
  EXPECT_TRUE(call.Finish().ok());
}

// A client channel that pings every `ping` even with nothing to send (as an
// engine plugin keeping a NAT mapping open does).
std::shared_ptr<grpc::Channel> PingingChannel(int port, absl::Duration ping) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS,
              static_cast<int>(absl::ToInt64Milliseconds(ping)));
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  return Connect(port, args);
}

// Pauses a real-time session and reads what was already on its way, up to the
// KIND_PAUSED event.
void OpenAndPause(SessionCall* call) {
  ASSERT_TRUE(call->Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  v1::Frame frame;
  ASSERT_TRUE(call->ReadFrame(&frame));
  ASSERT_TRUE(call->Write(ControlRequest(v1::Control::ACTION_PAUSE)));
  v1::SessionResponse response;
  while (call->Read(&response)) {
    if (response.has_event() &&
        response.event().kind() == v1::SessionEvent::KIND_PAUSED) {
      return;
    }
  }
  FAIL() << "no KIND_PAUSED event";
}

// Client keepalive pings at an interval the server allows keep a quiet
// (paused) session's connection: after 8 s of nothing but pings it resumes.
// (With gRPC's default 5-minute minimum the fourth ping, at about 6 s, ends
// it.) The server's own pings stay off meanwhile (30 s): a client that
// receives them has no reason to ping.
TEST(ServiceKeepalive, ClientPingsAtTheAllowedIntervalKeepAQuietSession) {
  ServerOptions options;
  options.min_client_ping_seconds = 1;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  SessionCall call(PingingChannel(server->port(), absl::Milliseconds(1500)),
                   absl::Seconds(20));
  OpenAndPause(&call);
  absl::SleepFor(absl::Seconds(8));
  EXPECT_EQ(server->service().active_sessions(), 1);
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_RESUME)));
  v1::Frame frame;
  EXPECT_TRUE(call.ReadFrame(&frame));
  ASSERT_TRUE(call.Write(ControlRequest(v1::Control::ACTION_CLOSE)));
  EXPECT_TRUE(call.Finish().ok());
}

// A client that pings a quiet connection more often than
// --min_client_ping_seconds is cut off (gRPC's GOAWAY too_many_pings), and
// its session is freed.
TEST(ServiceKeepalive, AClientPingingTooOftenIsCutOff) {
  ServerOptions options;
  options.min_client_ping_seconds = 60;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  SessionCall call(PingingChannel(server->port(), absl::Milliseconds(500)),
                   absl::Seconds(20));
  OpenAndPause(&call);
  const grpc::Status status = call.Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << status.error_message();
  EXPECT_TRUE(
      WaitFor([&] { return server->service().active_sessions() == 0; }));
}

// A loopback TCP proxy to `target_port` for one connection that can freeze:
// from Freeze() on it forwards nothing either way but keeps both sockets
// open, as a client that lost power or network does.
class FreezableProxy {
 public:
  explicit FreezableProxy(int target_port) : target_port_(target_port) {
    listener_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address = {};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof(address);
    if (bind(listener_, reinterpret_cast<sockaddr*>(&address), length) != 0 ||
        listen(listener_, 1) != 0 ||
        getsockname(listener_, reinterpret_cast<sockaddr*>(&address),
                    &length) != 0) {
      return;
    }
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this] { Run(); });
  }
  ~FreezableProxy() {
    stop_ = true;
    shutdown(listener_, SHUT_RDWR);
    if (thread_.joinable()) thread_.join();
    for (int fd : {listener_, client_, server_}) {
      if (fd >= 0) close(fd);
    }
  }
  int port() const { return port_; }
  void Freeze() { frozen_ = true; }

 private:
  void Run() {
    client_ = accept(listener_, nullptr, nullptr);
    if (client_ < 0) return;
    server_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in target = {};
    target.sin_family = AF_INET;
    target.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    target.sin_port = htons(static_cast<uint16_t>(target_port_));
    if (connect(server_, reinterpret_cast<sockaddr*>(&target),
                sizeof(target)) != 0) {
      return;
    }
    char buffer[16384];
    while (!stop_) {
      if (frozen_) {
        absl::SleepFor(absl::Milliseconds(20));
        continue;
      }
      pollfd fds[2] = {{client_, POLLIN, 0}, {server_, POLLIN, 0}};
      if (poll(fds, 2, 20) <= 0) continue;
      for (int i = 0; i < 2; ++i) {
        if ((fds[i].revents & (POLLIN | POLLHUP)) == 0) continue;
        const ssize_t n = read(fds[i].fd, buffer, sizeof(buffer));
        if (n <= 0) return;
        const int to = i == 0 ? server_ : client_;
        for (ssize_t sent = 0; sent < n;) {
          const ssize_t w = write(to, buffer + sent, n - sent);
          if (w <= 0) return;
          sent += w;
        }
      }
    }
  }

  const int target_port_;
  int listener_ = -1, client_ = -1, server_ = -1;
  int port_ = 0;
  std::atomic<bool> frozen_{false}, stop_{false};
  std::thread thread_;
};

// A client that vanishes without closing its socket stops answering the
// server's keepalive pings; the server then drops the connection and frees
// the session long before the idle timeout (60 s).
TEST(ServiceKeepalive, AClientThatStopsAnsweringPingsLosesItsSession) {
  ServerOptions options;
  options.keepalive_seconds = 0.5;
  options.keepalive_timeout_seconds = 1;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  FreezableProxy proxy(server->port());
  ASSERT_GT(proxy.port(), 0);
  SessionCall call(Connect(proxy.port()), absl::Seconds(20));
  OpenAndPause(&call);
  EXPECT_EQ(server->service().active_sessions(), 1);
  proxy.Freeze();
  EXPECT_TRUE(WaitFor([&] { return server->service().active_sessions() == 0; },
                      absl::Seconds(10)));
}

TEST(ServiceLimits, FrameLimitIsCappedByTheServerMaximum) {
  ServerOptions options;
  options.max_frames_per_session = 15;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  SessionCall call(Connect(server->port()));
  ASSERT_TRUE(
      call.Write(OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 1000)));
  EXPECT_EQ(ReadFrames(&call, 1000).size(), 15u);
  EXPECT_EQ(call.started().frame_limit(), 15u);
  EXPECT_TRUE(call.Finish().ok());
}

// A client that stops reading holds its session's generation back: the outbox
// stays bounded, frames are never dropped, and a backpressure event follows
// once it reads.
TEST(ServiceBackpressure, ASlowReaderIsHeldBackAndTold) {
  ServerOptions options;
  std::unique_ptr<AnimationServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 16 * 1024);
  auto channel = Connect(server->port(), args);
  SessionCall slow(channel);
  SessionCall healthy(Connect(server->port()));
  v1::SessionRequest open = OpenRequest("march", v1::PACING_REAL_TIME);
  open.mutable_open()->set_include_exp_map(true);
  open.mutable_open()->set_include_world_positions(true);
  ASSERT_TRUE(slow.Write(open));
  ASSERT_TRUE(healthy.Write(OpenRequest("march", v1::PACING_REAL_TIME)));
  std::vector<v1::SessionEvent> events;
  ASSERT_EQ(ReadFrames(&slow, 3, &events).size(), 3u);
  // The slow client stops reading for 3 s while the healthy one keeps its pace.
  const absl::Time start = absl::Now();
  std::vector<v1::Frame> healthy_frames = ReadFrames(&healthy, 90);
  const double elapsed = absl::ToDoubleSeconds(absl::Now() - start);
  ASSERT_EQ(healthy_frames.size(), 90u);
  EXPECT_NEAR(elapsed, 3.0, 0.45);
  // The queue holds at most its frames and its events (a backpressure report
  // can sit behind a full frame queue) plus the one write in flight.
  const int max_depth =
      options.outbox_frames + Outbox::Options{}.event_capacity + 1;
  EXPECT_LE(server->service().stats().max_outbox_depth, max_depth);
  // Reading again: consecutive frames, and a backpressure report.
  std::vector<v1::Frame> frames = ReadFrames(&slow, 60, &events);
  ASSERT_EQ(frames.size(), 60u);
  for (size_t i = 0; i < frames.size(); ++i)
    EXPECT_EQ(frames[i].index(), i + 3);
  uint64_t held_back = 0;
  for (const v1::SessionEvent& event : events) {
    if (event.kind() == v1::SessionEvent::KIND_BACKPRESSURE) {
      held_back = std::max(held_back, event.frames_held_back());
    }
  }
  EXPECT_GT(held_back, 30u)
      << "about 3 s of frame periods minus what gRPC buffered";
  EXPECT_LE(server->service().stats().max_outbox_depth, max_depth);
}

}  // namespace
}  // namespace stylemotion::server
