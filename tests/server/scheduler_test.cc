// The scheduler with generation threads (issue 5, "Threads"): sharded ticks
// give bit-identically the frames of each session alone; sessions join and
// leave while shards run; Stop ends everything with the threads; lookahead
// sends the same frames on schedule. Sessions are driven directly (no gRPC),
// through outboxes whose writer completes every write at once.
#include "server/scheduler.h"

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "server/conversions.h"
#include "server/frame_output.h"
#include "server/monotonic_clock.h"
#include "server/requests.h"
#include "server/shard_split.h"
#include "server/worker_pool.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

namespace v1 = ::stylemotion::v1;
using testing::LoadModels;
using testing::OpenRequest;
using testing::StyleRequest;
using testing::WaitFor;
using testing::Weight;

// Records every message and completes each write at once (on the pushing
// thread, outside the outbox lock), so an outbox never fills.
class RecordingWriter : public StreamWriter {
 public:
  explicit RecordingWriter(Outbox::Options options = {})
      : outbox_(std::make_shared<Outbox>(options, MonotonicNow())) {
    outbox_->Attach(this);
  }
  ~RecordingWriter() override { outbox_->Detach(); }

  void StartWriteMessage(const v1::SessionResponse* message) override {
    {
      absl::MutexLock lock(&mu_);
      if (message->has_frame()) frames_.push_back(message->frame());
    }
    outbox_->OnWriteDone(true);
  }
  void FinishStream(const absl::Status& status) override {
    absl::MutexLock lock(&mu_);
    status_ = status;
    finished_ = true;
  }

  const std::shared_ptr<Outbox>& outbox() const { return outbox_; }
  bool finished() const {
    absl::MutexLock lock(&mu_);
    return finished_;
  }
  absl::StatusCode code() const {
    absl::MutexLock lock(&mu_);
    return status_.code();
  }
  std::vector<v1::Frame> frames() const {
    absl::MutexLock lock(&mu_);
    return frames_;
  }
  void ForgetFrames() {
    absl::MutexLock lock(&mu_);
    frames_.clear();
    frames_.shrink_to_fit();
  }

 private:
  const std::shared_ptr<Outbox> outbox_;
  mutable absl::Mutex mu_;
  std::vector<v1::Frame> frames_ ABSL_GUARDED_BY(mu_);
  absl::Status status_ ABSL_GUARDED_BY(mu_);
  bool finished_ ABSL_GUARDED_BY(mu_) = false;
};

// A mix of modes and styles on the default HFCRBM, 10 Gibbs iterations.
struct SessionSpec {
  std::vector<std::pair<std::string, float>> style;
  v1::InterpolationMode mode = v1::INTERPOLATION_MODE_MULTI_PATH;
  uint64_t seed = 1;
};

std::vector<SessionSpec> MixedSpecs(int count) {
  std::vector<SessionSpec> specs;
  for (int i = 0; i < count; ++i) {
    SessionSpec spec;
    spec.seed = 100 + i;
    switch (i % 3) {
      case 0:
        spec.style = {{"march", 0.5f}, {"quickwalk", 0.5f}};
        break;
      case 1:
        spec.style = {{"sadwalk", 1.0f}};
        break;
      default:
        spec.style = {{"march", 0.3f}, {"slowwalk", 0.7f}};
        spec.mode = v1::INTERPOLATION_MODE_STYLE_LABEL;
        break;
    }
    specs.push_back(spec);
  }
  return specs;
}

SessionConfig MakeConfig(const ModelRegistry& registry, const SessionSpec& spec,
                         v1::Pacing pacing, uint64_t frames, bool mean_field) {
  v1::SessionRequest request = OpenRequest("march", pacing, frames, spec.seed);
  v1::OpenSession* open = request.mutable_open();
  open->clear_style();
  for (const auto& [style, weight] : spec.style)
    *open->add_style() = Weight(style, weight);
  open->set_mode(spec.mode);
  absl::StatusOr<SessionConfig> config =
      SessionConfigFromProto(*open, registry);
  EXPECT_TRUE(config.ok()) << config.status();
  config->generator.mean_field = mean_field;
  return *std::move(config);
}

// The frames each session gets alone (Generator::Step, a batch of one).
std::vector<v1::Frame> AloneFrames(const SessionConfig& config, int frames) {
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Create(config.model, config.generator);
  EXPECT_TRUE(generator.ok()) << generator.status();
  std::vector<v1::Frame> out(frames);
  GeneratedFrame frame;
  for (int i = 0; i < frames; ++i) {
    (*generator)->Step(&frame);
    FillFrame(*config.model, frame, config.frame, &out[i]);
  }
  return out;
}

bool SameFrames(const std::vector<v1::Frame>& a,
                const std::vector<v1::Frame>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    v1::Frame x = a[i], y = b[i];
    x.clear_lateness_seconds();
    y.clear_lateness_seconds();
    x.clear_due_unix_micros();  // the schedule's, not the motion's
    y.clear_due_unix_micros();
    if (x.SerializeAsString() != y.SerializeAsString()) return false;
  }
  return true;
}

SchedulerOptions Options(int threads, int lookahead_frames = 0) {
  SchedulerOptions options;
  options.max_sessions = 32;
  options.generation_threads = threads;
  options.lookahead_frames = lookahead_frames;
  return options;
}

// Opens every session before the loop starts, so all of them run in the same
// passes (fast pacing: every pass steps every session, the writers never fill)
// and the shard composition is fixed; returns each session's frames.
std::vector<std::vector<v1::Frame>> RunFast(
    const ModelRegistry& registry, const std::vector<SessionSpec>& specs,
    int threads, int frames, bool mean_field) {
  Scheduler scheduler(Options(threads));
  std::vector<std::unique_ptr<RecordingWriter>> writers;
  for (size_t i = 0; i < specs.size(); ++i) {
    writers.push_back(std::make_unique<RecordingWriter>());
    // Ids in spec order (the map orders sessions by id).
    scheduler.Open(absl::StrCat("s", 10 + i), writers.back()->outbox(),
                   MakeConfig(registry, specs[i], v1::PACING_AS_FAST_AS_READ,
                              frames, mean_field));
  }
  scheduler.Start();
  for (const auto& writer : writers) {
    EXPECT_TRUE(WaitFor([&] { return writer->finished(); }, absl::Seconds(60)));
  }
  scheduler.Stop();
  std::vector<std::vector<v1::Frame>> out;
  for (const auto& writer : writers) {
    EXPECT_EQ(writer->code(), absl::StatusCode::kOk);
    out.push_back(writer->frames());
  }
  return out;
}

std::vector<int> Split(const std::vector<int>& weights, int shards) {
  std::vector<int> ends(shards);
  SplitByWeight(weights, absl::MakeSpan(ends));
  return ends;
}

TEST(SplitByWeight, BalancesRowsAndKeepsEveryShardNonEmpty) {
  // Equal weights: the session-count split.
  EXPECT_EQ(Split({2, 2, 2, 2, 2}, 2), (std::vector<int>{2, 5}));
  EXPECT_EQ(Split({1, 1, 1, 1, 1, 1}, 3), (std::vector<int>{2, 4, 6}));
  // Sessions in a transition (4 rows) at the front: fewer of them per shard.
  EXPECT_EQ(Split({4, 4, 4, 2, 2, 2, 2, 2, 2}, 2), (std::vector<int>{3, 9}));
  // One heavy session cannot be split; the others still get a shard each.
  EXPECT_EQ(Split({100, 1, 1}, 3), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(Split({1, 1, 100}, 2), (std::vector<int>{2, 3}));
  EXPECT_EQ(Split({7}, 1), (std::vector<int>{1}));
  // Every split is contiguous, ordered and covers everything.
  for (int n = 1; n <= 12; ++n) {
    std::vector<int> weights;
    for (int i = 0; i < n; ++i) weights.push_back(1 + (i * 7) % 5);
    for (int shards = 1; shards <= n; ++shards) {
      const std::vector<int> ends = Split(weights, shards);
      int begin = 0;
      for (int end : ends) {
        EXPECT_GT(end, begin) << n << " items, " << shards << " shards";
        begin = end;
      }
      EXPECT_EQ(begin, n);
    }
  }
}

TEST(ShardPool, RunsEveryShardOnceOnItsOwnThread) {
  ShardPool pool(3);
  EXPECT_EQ(pool.threads(), 3);
  for (int round = 0; round < 200; ++round) {
    const int shards = 1 + round % 3;
    std::vector<std::thread::id> ran(3);
    std::vector<int> calls(3, 0);
    pool.Run(shards, [&](int shard) {
      ran[shard] = std::this_thread::get_id();
      ++calls[shard];
    });
    for (int k = 0; k < 3; ++k) EXPECT_EQ(calls[k], k < shards ? 1 : 0);
    EXPECT_EQ(ran[0], std::this_thread::get_id());
    std::set<std::thread::id> distinct(ran.begin(), ran.begin() + shards);
    EXPECT_EQ(static_cast<int>(distinct.size()), shards);
  }
}

class ThreadedSchedulerTest : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    registry_ = LoadModels();
    ASSERT_NE(registry_, nullptr);
  }
  std::unique_ptr<ModelRegistry> registry_;
};

// A session's frames in any shard of any tick are bit-identical to the
// session stepped alone, sampled or mean field (batch_stepper.h).
TEST_P(ThreadedSchedulerTest, FramesAreBitIdenticalToEachSessionAlone) {
  constexpr int kFrames = 6;
  const std::vector<SessionSpec> specs = MixedSpecs(7);
  for (const bool mean_field : {false, true}) {
    const std::vector<std::vector<v1::Frame>> got =
        RunFast(*registry_, specs, GetParam(), kFrames, mean_field);
    ASSERT_EQ(got.size(), specs.size());
    for (size_t i = 0; i < specs.size(); ++i) {
      const std::vector<v1::Frame> alone = AloneFrames(
          MakeConfig(*registry_, specs[i], v1::PACING_AS_FAST_AS_READ, kFrames,
                     mean_field),
          kFrames);
      ASSERT_EQ(got[i].size(), alone.size()) << "session " << i;
      for (int f = 0; f < kFrames; ++f)
        EXPECT_EQ(got[i][f].index(), static_cast<uint64_t>(f));
      EXPECT_TRUE(SameFrames(got[i], alone))
          << "session " << i << " threads=" << GetParam()
          << " mean_field=" << mean_field;
    }
  }
}

// Real-time sessions open and leave while ticks run on the shard threads;
// every session that stays gets all its frames in order, and the slots free.
TEST_P(ThreadedSchedulerTest, SessionsJoinAndLeaveDuringThreadedTicks) {
  Scheduler scheduler(Options(GetParam()));
  scheduler.Start();
  constexpr int kSessions = 12, kFrames = 12;
  const std::vector<SessionSpec> specs = MixedSpecs(kSessions);
  std::vector<std::unique_ptr<RecordingWriter>> writers;
  for (int i = 0; i < kSessions; ++i) {
    writers.push_back(std::make_unique<RecordingWriter>());
    scheduler.Open(
        absl::StrCat("rt", i), writers.back()->outbox(),
        MakeConfig(*registry_, specs[i], v1::PACING_REAL_TIME, kFrames,
                   /*mean_field=*/false));
    if (i % 4 == 3) scheduler.Cancel(absl::StrCat("rt", i - 2), "test leave");
    absl::SleepFor(absl::Milliseconds(15));  // joins land mid-schedule
  }
  for (int i = 0; i < kSessions; ++i) {
    ASSERT_TRUE(
        WaitFor([&] { return writers[i]->finished(); }, absl::Seconds(20)))
        << "session " << i;
    const bool cancelled = i % 4 == 1;
    if (cancelled) {
      EXPECT_EQ(writers[i]->code(), absl::StatusCode::kCancelled);
      continue;
    }
    EXPECT_EQ(writers[i]->code(), absl::StatusCode::kOk) << "session " << i;
    const std::vector<v1::Frame> frames = writers[i]->frames();
    ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames)) << "session " << i;
    for (int f = 0; f < kFrames; ++f)
      EXPECT_EQ(frames[f].index(), static_cast<uint64_t>(f));
  }
  EXPECT_TRUE(WaitFor([&] { return scheduler.active_sessions() == 0; }));
  const SchedulerStats stats = scheduler.stats();
  EXPECT_EQ(stats.sessions_admitted, kSessions);
  EXPECT_GT(stats.batches, 0);
  scheduler.Stop();
}

// Stop with sessions mid-stream ends them all with UNAVAILABLE and joins the
// loop and the shard threads.
TEST_P(ThreadedSchedulerTest, StopEndsOpenSessionsAndJoinsTheThreads) {
  std::vector<std::unique_ptr<RecordingWriter>> writers;
  {
    Scheduler scheduler(Options(GetParam()));
    scheduler.Start();
    const std::vector<SessionSpec> specs = MixedSpecs(6);
    for (int i = 0; i < 6; ++i) {
      writers.push_back(std::make_unique<RecordingWriter>());
      scheduler.Open(
          absl::StrCat("stop", i), writers.back()->outbox(),
          MakeConfig(*registry_, specs[i],
                     i % 2 ? v1::PACING_REAL_TIME : v1::PACING_AS_FAST_AS_READ,
                     0, false));
    }
    ASSERT_TRUE(WaitFor([&] {
      for (const auto& w : writers)
        if (w->frames().size() < 3) return false;
      return true;
    }));
    scheduler.Stop();
    scheduler.Stop();  // idempotent
  }
  for (const auto& writer : writers) {
    EXPECT_TRUE(writer->finished());
    EXPECT_EQ(writer->code(), absl::StatusCode::kUnavailable);
  }
}

// Lookahead of 1 and 3 frames: the same frames as the session alone arrive in
// order, none before it is due, and the stream ends OK after the last one
// (the frames held in the outbox at the frame limit are drained, not lost).
TEST_P(ThreadedSchedulerTest, LookaheadSendsTheSameFramesOnSchedule) {
  constexpr int kFrames = 10;
  const std::vector<SessionSpec> specs = MixedSpecs(4);
  for (const int lookahead : {1, 3}) {
    SCOPED_TRACE(absl::StrCat("lookahead ", lookahead, " frames"));
    Scheduler scheduler(Options(GetParam(), lookahead));
    std::vector<std::unique_ptr<RecordingWriter>> writers;
    for (size_t i = 0; i < specs.size(); ++i) {
      writers.push_back(std::make_unique<RecordingWriter>());
      scheduler.Open(absl::StrCat("la", i), writers.back()->outbox(),
                     MakeConfig(*registry_, specs[i], v1::PACING_REAL_TIME,
                                kFrames, true));
    }
    const absl::Time start = MonotonicNow();
    scheduler.Start();
    for (const auto& writer : writers)
      ASSERT_TRUE(WaitFor([&] { return writer->finished(); }));
    // 10 frames at 30 fps take at least 9 periods however early they were
    // generated.
    EXPECT_GE(MonotonicNow() - start, absl::Milliseconds(290));
    scheduler.Stop();
    for (size_t i = 0; i < specs.size(); ++i) {
      EXPECT_EQ(writers[i]->code(), absl::StatusCode::kOk);
      const std::vector<v1::Frame> got = writers[i]->frames();
      const std::vector<v1::Frame> alone = AloneFrames(
          MakeConfig(*registry_, specs[i], v1::PACING_REAL_TIME, kFrames, true),
          kFrames);
      ASSERT_EQ(got.size(), alone.size());
      for (int f = 0; f < kFrames; ++f)
        EXPECT_EQ(got[f].index(), static_cast<uint64_t>(f));
      EXPECT_TRUE(SameFrames(got, alone)) << "session " << i;
    }
  }
}

// Pause and resume with frames still queued from before the pause
// (lookahead): the resumed schedule starts after them, so the new frames do
// not fall due while they wait behind the old ones. Driven by hand, with an
// outbox that has no stream, so the queued frames stay queued.
TEST(SessionLookahead, ResumeContinuesAfterTheFramesStillQueued) {
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  ASSERT_NE(registry, nullptr);
  constexpr int kLookahead = 3;
  const SessionSpec spec = MixedSpecs(1)[0];
  auto outbox =
      std::make_shared<Outbox>(Outbox::Options{8, 8, nullptr}, MonotonicNow());
  FramePacer pacer;  // not started: nothing is released
  const absl::Time t0 = absl::FromUnixSeconds(1000000);
  absl::StatusOr<std::unique_ptr<Session>> created = Session::Create(
      "s", MakeConfig(*registry, spec, v1::PACING_REAL_TIME, 100, true), outbox,
      100, t0, t0, kLookahead, &pacer);
  ASSERT_TRUE(created.ok()) << created.status();
  Session& session = **created;
  const absl::Duration period = absl::Seconds(1.0 / session.model().fps);
  // At t0 the frames due t0 .. t0 + 3 periods may be generated.
  int generated = 0;
  while (session.ReadyToStep(t0) && generated < 10) {
    session.generator().Step(session.frame_buffer());
    session.FrameStepped();
    ++generated;
  }
  EXPECT_EQ(generated, kLookahead + 1);
  EXPECT_EQ(pacer.pending(), kLookahead + 1);
  EXPECT_EQ(session.NextDue(t0), t0 + period);  // the next one's turn

  // Resumed one period later: frame 4 stays due at t0 + 4 periods.
  session.Pause();
  EXPECT_EQ(session.NextDue(t0), absl::InfiniteFuture());
  session.Resume(t0 + period);
  EXPECT_EQ(session.NextDue(t0 + period),
            t0 + (kLookahead + 1) * period - kLookahead * period);
  EXPECT_FALSE(session.ReadyToStep(t0));

  // Resumed long after the queued frames: the schedule restarts there.
  session.Pause();
  const absl::Time later = t0 + absl::Seconds(10);
  session.Resume(later);
  EXPECT_EQ(session.NextDue(later), later - kLookahead * period);
  EXPECT_TRUE(session.ReadyToStep(later));
}

// A stream whose first write never completes: a client that stopped reading.
class StalledWriter : public StreamWriter {
 public:
  StalledWriter()
      : outbox_(std::make_shared<Outbox>(Outbox::Options{8, 8, nullptr},
                                         MonotonicNow())) {
    outbox_->Attach(this);
  }
  ~StalledWriter() override { outbox_->Detach(); }
  void StartWriteMessage(const v1::SessionResponse*) override {}
  void FinishStream(const absl::Status&) override {}
  const std::shared_ptr<Outbox>& outbox() const { return outbox_; }

 private:
  const std::shared_ptr<Outbox> outbox_;
};

// The scheduler's counters of what slow readers cost, added when a session
// ends (the /metrics counters stylemotion_events_dropped_total and
// stylemotion_frames_held_back_total).
TEST(SchedulerStats, CountEventsDroppedAndFramesHeldBackWhenASessionEnds) {
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  ASSERT_NE(registry, nullptr);
  Scheduler scheduler(Options(1));
  StalledWriter writer;
  const SessionConfig config =
      MakeConfig(*registry, MixedSpecs(1)[0], v1::PACING_REAL_TIME, 0,
                 /*mean_field=*/false);
  absl::StatusOr<StyleChange> change =
      StyleChangeFromProto(StyleRequest("sadwalk", 1).style(), *config.model);
  ASSERT_TRUE(change.ok()) << change.status();
  scheduler.Open("slow", writer.outbox(), config);
  scheduler.Start();
  // `started` is the write that never completes; 8 events fit behind it.
  constexpr int kUpdates = 20;
  for (int i = 0; i < kUpdates; ++i) scheduler.UpdateStyle("slow", *change);
  // The 8 frame slots fill, then each period is held back.
  absl::SleepFor(absl::Milliseconds(500));
  scheduler.Cancel("slow", "test");
  ASSERT_TRUE(WaitFor([&] { return scheduler.active_sessions() == 0; }));
  const SchedulerStats stats = scheduler.stats();
  scheduler.Stop();
  EXPECT_EQ(stats.events_dropped, kUpdates - 8);
  EXPECT_GT(stats.frames_held_back, 0);
}

// What an idle session costs the scheduler's side (Session, Generator,
// Outbox; not gRPC's call and stream state): heap bytes per session after its
// first frame and a pause, as docs/PERFORMANCE.md's --pause_sessions run.
TEST(SchedulerMemory, AnIdleSessionHoldsLittleHeap) {
  std::unique_ptr<ModelRegistry> registry = LoadModels();
  ASSERT_NE(registry, nullptr);
  constexpr int kSessions = 32;
  SchedulerOptions options = Options(2);
  options.max_sessions = kSessions + 1;
  Scheduler scheduler(options);
  scheduler.Start();
  const SessionSpec spec = MixedSpecs(1)[0];  // 2-style multi-path
  // Warm-up session: the steppers and other first-use allocations.
  std::vector<std::unique_ptr<RecordingWriter>> writers;
  auto open_and_pause = [&](const std::string& id) {
    writers.push_back(std::make_unique<RecordingWriter>());
    RecordingWriter& writer = *writers.back();
    scheduler.Open(id, writer.outbox(),
                   MakeConfig(*registry, spec, v1::PACING_REAL_TIME, 0, false));
    EXPECT_TRUE(WaitFor([&] { return !writer.frames().empty(); }));
    scheduler.Control(id, ControlAction::kPause);
    writer.ForgetFrames();
  };
  open_and_pause("warm");
  absl::SleepFor(absl::Milliseconds(100));
  const size_t before = mallinfo2().uordblks;
  for (int i = 0; i < kSessions; ++i) open_and_pause(absl::StrCat("idle", i));
  absl::SleepFor(absl::Milliseconds(100));
  const size_t after = mallinfo2().uordblks;
  const double per_session = static_cast<double>(after - before) / kSessions;
  RecordProperty("heap_bytes_per_idle_session", std::to_string(per_session));
  std::printf("heap per idle session: %.0f bytes\n", per_session);
  // Measured 27 KB (the history window is 17 KB of it); gRPC adds its call
  // and stream state on top.
  EXPECT_LT(per_session, 30 * 1024);
  scheduler.Stop();
}

INSTANTIATE_TEST_SUITE_P(GenerationThreads, ThreadedSchedulerTest,
                         ::testing::Values(1, 2, 3),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return absl::StrCat("Threads", info.param);
                         });

}  // namespace
}  // namespace stylemotion::server
