#include "server/outbox.h"

#include <memory>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "server/monotonic_clock.h"

namespace stylemotion::server {
namespace {

namespace v1 = ::stylemotion::v1;

// Records what the outbox asks of the stream; completes writes only when told.
class FakeWriter : public StreamWriter {
 public:
  void StartWriteMessage(const v1::SessionResponse* message) override {
    ++writes_in_flight;
    written.push_back(*message);
  }
  void FinishStream(const absl::Status& status) override {
    ++finishes;
    finish_status = status;
  }
  int writes_in_flight = 0;
  int finishes = 0;
  absl::Status finish_status;
  std::vector<v1::SessionResponse> written;
};

v1::SessionResponse FrameMessage(uint64_t index) {
  v1::SessionResponse response;
  response.mutable_frame()->set_index(index);
  return response;
}

v1::SessionResponse EventMessage() {
  v1::SessionResponse response;
  response.mutable_event()->set_kind(v1::SessionEvent::KIND_PAUSED);
  return response;
}

class OutboxTest : public ::testing::Test {
 protected:
  OutboxTest() : outbox_(Outbox::Options{3, 2, nullptr}, MonotonicNow()) {
    outbox_.Attach(&writer_);
  }
  // Completes the write in flight, as OnWriteDone would.
  void CompleteWrite(bool ok = true) {
    ASSERT_EQ(writer_.writes_in_flight, 1);
    writer_.writes_in_flight = 0;
    outbox_.OnWriteDone(ok);
  }

  FakeWriter writer_;
  Outbox outbox_;
};

TEST_F(OutboxTest, KeepsOneWriteInFlightAndBoundsQueuedFrames) {
  for (uint64_t i = 0; i < 4; ++i)
    EXPECT_TRUE(outbox_.PushFrame(FrameMessage(i), {}));
  // One in flight plus three queued: the fifth frame has no room.
  EXPECT_EQ(writer_.writes_in_flight, 1);
  EXPECT_EQ(outbox_.FrameRoom(), 0);
  EXPECT_FALSE(outbox_.PushFrame(FrameMessage(4), {}));
  for (int i = 0; i < 4; ++i) CompleteWrite();
  ASSERT_EQ(writer_.written.size(), 4u);
  for (uint64_t i = 0; i < 4; ++i)
    EXPECT_EQ(writer_.written[i].frame().index(), i);
  EXPECT_EQ(outbox_.FrameRoom(), 3);
  EXPECT_LE(outbox_.high_water(), 4);
}

TEST_F(OutboxTest, EventsHaveTheirOwnBudgetAndDropsAreCounted) {
  EXPECT_TRUE(
      outbox_.PushEvent(EventMessage()));  // goes straight to the stream
  EXPECT_TRUE(outbox_.PushEvent(EventMessage()));
  EXPECT_TRUE(outbox_.PushEvent(EventMessage()));
  EXPECT_FALSE(outbox_.PushEvent(EventMessage()));
  EXPECT_EQ(outbox_.events_dropped(), 1);
  EXPECT_EQ(outbox_.FrameRoom(), 3);
}

TEST_F(OutboxTest, DrainingFinishWaitsForQueuedFramesAndHappensOnce) {
  outbox_.PushFrame(FrameMessage(0), {});
  outbox_.PushFrame(FrameMessage(1), {});
  outbox_.RequestFinish(absl::OkStatus(), /*drain=*/true);
  EXPECT_EQ(outbox_.FrameRoom(), 0);
  EXPECT_FALSE(outbox_.PushFrame(FrameMessage(2), {}));
  EXPECT_EQ(writer_.finishes, 0);
  CompleteWrite();
  EXPECT_EQ(writer_.finishes, 0);
  CompleteWrite();
  EXPECT_EQ(writer_.finishes, 1);
  EXPECT_TRUE(writer_.finish_status.ok());
  outbox_.RequestFinish(absl::UnavailableError("late"), false);
  EXPECT_EQ(writer_.finishes, 1);
  EXPECT_EQ(writer_.written.size(), 2u);
}

TEST_F(OutboxTest, ImmediateFinishDiscardsTheQueueButWaitsForTheWriteInFlight) {
  outbox_.PushFrame(FrameMessage(0), {});
  outbox_.PushFrame(FrameMessage(1), {});
  outbox_.RequestFinish(absl::UnavailableError("bye"), false);
  EXPECT_EQ(writer_.finishes, 0);  // never Finish with a write outstanding
  CompleteWrite(/*ok=*/false);
  EXPECT_EQ(writer_.finishes, 1);
  EXPECT_EQ(writer_.finish_status.code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(writer_.written.size(), 1u);
}

// A draining OK says every frame was sent; an error that cuts the drain short
// drops the queued frames, so its status is the one the client gets.
TEST_F(OutboxTest, AnErrorWhileDrainingReplacesTheDrainingOk) {
  outbox_.PushFrame(FrameMessage(0), {});
  outbox_.PushFrame(FrameMessage(1), {});
  outbox_.RequestFinish(absl::OkStatus(), /*drain=*/true);
  outbox_.RequestFinish(absl::InternalError("broken"),
                        /*drain=*/false);
  EXPECT_EQ(writer_.finishes, 0);  // the write in flight first
  CompleteWrite();
  EXPECT_EQ(writer_.finishes, 1);
  EXPECT_EQ(writer_.finish_status.code(), absl::StatusCode::kInternal);
  EXPECT_EQ(writer_.written.size(), 1u);  // frame 1 was dropped
}

// An immediate finish keeps the first immediate one's status.
TEST_F(OutboxTest, TheFirstImmediateFinishKeepsItsStatus) {
  outbox_.PushFrame(FrameMessage(0), {});
  outbox_.RequestFinish(absl::InvalidArgumentError("bad"),
                        /*drain=*/false);
  outbox_.RequestFinish(absl::CancelledError("gone"),
                        /*drain=*/false);
  CompleteWrite();
  EXPECT_EQ(writer_.finishes, 1);
  EXPECT_EQ(writer_.finish_status.code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(OutboxTest, AFailedWriteEndsTheStreamWithCancelled) {
  outbox_.PushFrame(FrameMessage(0), {});
  outbox_.PushFrame(FrameMessage(1), {});
  CompleteWrite(/*ok=*/false);
  EXPECT_TRUE(outbox_.finish_requested());
  EXPECT_EQ(writer_.finishes, 1);
  EXPECT_EQ(writer_.finish_status.code(), absl::StatusCode::kCancelled);
}

TEST_F(OutboxTest, FillsLatenessAndDueTimeWhenTheWriteStarts) {
  // Due times are on the server's monotonic clock; the frame says when that
  // was on the wall clock (to a microsecond or so: two clock reads, which a
  // preemption between them moves further; 1 ms of slack).
  const absl::Time due = MonotonicNow() - absl::Milliseconds(50);
  outbox_.PushFrame(FrameMessage(0), due);
  ASSERT_EQ(writer_.written.size(), 1u);
  EXPECT_GE(writer_.written[0].frame().lateness_seconds(), 0.05);
  EXPECT_LT(writer_.written[0].frame().lateness_seconds(), 5.0);
  EXPECT_NEAR(writer_.written[0].frame().due_unix_micros(),
              absl::ToUnixMicros(ToWallTime(due)), 1000);
  EXPECT_NEAR(writer_.written[0].frame().due_unix_micros(),
              absl::ToUnixMicros(absl::Now() - absl::Milliseconds(50)), 50000);
  // Not paced: neither.
  CompleteWrite();
  outbox_.PushFrame(FrameMessage(1), {});
  ASSERT_EQ(writer_.written.size(), 2u);
  EXPECT_EQ(writer_.written[1].frame().lateness_seconds(), 0);
  EXPECT_EQ(writer_.written[1].frame().due_unix_micros(), 0);
}

TEST_F(OutboxTest, CallsOnRoomAfterEachCompletedWrite) {
  int calls = 0;
  outbox_.SetOnRoom([&calls] { ++calls; });
  outbox_.PushFrame(FrameMessage(0), {});
  CompleteWrite();
  EXPECT_EQ(calls, 1);
}

// A frame queued ahead of its due time (lookahead) is not written before
// SendDue() at or after that time, and what is queued behind it waits with it.
TEST_F(OutboxTest, HeldFramesWaitForTheirDueTimeAndKeepOrder) {
  const absl::Time now = MonotonicNow();
  EXPECT_TRUE(outbox_.PushFrame(FrameMessage(0), now - absl::Milliseconds(1),
                                /*hold=*/true));
  EXPECT_EQ(writer_.writes_in_flight, 1);  // already due: written at once
  EXPECT_TRUE(outbox_.PushFrame(FrameMessage(1), now + absl::Hours(1),
                                /*hold=*/true));
  EXPECT_TRUE(outbox_.PushEvent(EventMessage()));
  CompleteWrite();
  outbox_.SendDue();  // frame 1 is an hour early
  EXPECT_EQ(writer_.writes_in_flight, 0);
  EXPECT_EQ(writer_.written.size(), 1u);
  // Held frames count against the room.
  EXPECT_EQ(outbox_.FrameRoom(), 2);
  // A draining finish waits for the held frame too.
  outbox_.RequestFinish(absl::OkStatus(), /*drain=*/true);
  EXPECT_EQ(writer_.finishes, 0);
}

// Crowds: a character that joins while another has frames queued for later
// ticks is not queued behind them: its start (an event) passes them, its
// frames pass the other's frames due later; each character's own messages
// keep their order. (One write stays in flight while the queue fills, so the
// order of the writes that follow is the queue's.)
TEST(OutboxHold, AJoiningCharacterPassesOtherCharactersLaterHeldFrames) {
  FakeWriter writer;
  Outbox outbox(Outbox::Options{8, 4, nullptr}, MonotonicNow());
  outbox.Attach(&writer);
  auto frame_of = [](const std::string& character, uint64_t index) {
    v1::SessionResponse response = FrameMessage(index);
    response.mutable_frame()->set_character_id(character);
    return response;
  };
  const absl::Time base = MonotonicNow() - absl::Seconds(5);
  const absl::Duration period = absl::Milliseconds(33);
  ASSERT_TRUE(outbox.PushFrame(frame_of("", 0), base, true));  // in flight
  for (uint64_t i = 1; i <= 3; ++i) {
    ASSERT_TRUE(outbox.PushFrame(frame_of("a", i), base + period * i, true));
  }
  v1::SessionResponse started;
  started.mutable_started()->set_character_id("b");
  ASSERT_TRUE(outbox.PushEvent(started));
  for (uint64_t i = 1; i <= 2; ++i) {
    ASSERT_TRUE(outbox.PushFrame(frame_of("b", i), base + period * i, true));
  }
  ASSERT_TRUE(outbox.PushFrame(frame_of("a", 4), base + period * 4, true));

  std::vector<std::string> order;
  while (writer.writes_in_flight == 1) {
    writer.writes_in_flight = 0;
    outbox.OnWriteDone(true);
  }
  for (const v1::SessionResponse& m : writer.written) {
    order.push_back(m.has_started() ? "started " + m.started().character_id()
                                    : m.frame().character_id() +
                                          std::to_string(m.frame().index()));
  }
  EXPECT_EQ(order, (std::vector<std::string>{"0", "started b", "a1", "b1", "a2",
                                             "b2", "a3", "a4"}));
  outbox.Detach();
}

// Sessions sharing an outbox (a crowd) reserve their frame's slot when they
// are found ready, so a pass that steps them all never finds it full.
TEST(OutboxHold, AReservedSlotIsKeptForItsFrame) {
  FakeWriter writer;
  Outbox outbox(Outbox::Options{2, 2, nullptr}, MonotonicNow());
  outbox.Attach(&writer);
  const absl::Time later = MonotonicNow() + absl::Hours(1);
  ASSERT_TRUE(outbox.PushFrame(FrameMessage(0), later, true));
  EXPECT_TRUE(outbox.ReserveFrame());   // the last slot
  EXPECT_FALSE(outbox.ReserveFrame());  // a second character must wait
  EXPECT_EQ(outbox.FrameRoom(), 0);
  EXPECT_TRUE(outbox.PushFrame(FrameMessage(1), later, true));
  EXPECT_FALSE(outbox.PushFrame(FrameMessage(2), later, true));
  outbox.Detach();
}

TEST(OutboxHold, SendDueWritesAHeldFrameOnceItIsDue) {
  FakeWriter writer;
  Outbox outbox(Outbox::Options{3, 2, nullptr}, MonotonicNow());
  outbox.Attach(&writer);
  const absl::Time due = MonotonicNow() + absl::Milliseconds(200);
  EXPECT_TRUE(outbox.PushFrame(FrameMessage(7), due, /*hold=*/true));
  EXPECT_EQ(writer.writes_in_flight, 0);
  while (MonotonicNow() < due) absl::SleepFor(absl::Milliseconds(5));
  outbox.SendDue();
  ASSERT_EQ(writer.written.size(), 1u);
  EXPECT_EQ(writer.written[0].frame().index(), 7u);
  EXPECT_GE(writer.written[0].frame().lateness_seconds(), 0);
  outbox.Detach();
}

// Each frame's write counts its lateness, the stream's first frame the time
// since the stream started, and a frame that carries a style update's read
// time the delay since then; events count in none of them.
TEST(Outbox, CountsTheLatenciesOfFrameWrites) {
  auto latencies = std::make_shared<StreamLatencies>();
  Outbox::Options options{3, 2, latencies};
  const absl::Time start = MonotonicNow() - absl::Milliseconds(300);
  Outbox outbox(options, start);
  FakeWriter writer;
  outbox.Attach(&writer);
  outbox.PushEvent(EventMessage());
  outbox.OnWriteDone(true);
  EXPECT_EQ(latencies->time_to_first_frame.Read().count, 0);

  const absl::Time now = MonotonicNow();
  outbox.PushFrame(FrameMessage(0), now - absl::Milliseconds(40));
  outbox.OnWriteDone(true);
  outbox.PushFrame(FrameMessage(1), now - absl::Milliseconds(2),
                   /*hold=*/false,
                   /*style_received=*/now - absl::Milliseconds(70));
  outbox.OnWriteDone(true);
  outbox.PushFrame(FrameMessage(2), {});  // fast pacing: no due time
  outbox.OnWriteDone(true);
  ASSERT_EQ(writer.written.size(), 4u);

  const LatencyHistogram::Snapshot lateness = latencies->frame_lateness.Read();
  EXPECT_EQ(lateness.count, 2);
  EXPECT_GE(lateness.sum_seconds, 0.042);
  EXPECT_LT(lateness.sum_seconds, 5);
  const LatencyHistogram::Snapshot first =
      latencies->time_to_first_frame.Read();
  EXPECT_EQ(first.count, 1);
  EXPECT_GE(first.sum_seconds, 0.3);
  EXPECT_LT(first.sum_seconds, 5);
  const LatencyHistogram::Snapshot style = latencies->style_update_delay.Read();
  EXPECT_EQ(style.count, 1);
  EXPECT_GE(style.sum_seconds, 0.07);
  EXPECT_LT(style.sum_seconds, 5);
  outbox.Detach();
}

TEST(Outbox, NothingIsWrittenWithoutAStream) {
  Outbox outbox(Outbox::Options{}, MonotonicNow());
  EXPECT_TRUE(outbox.PushFrame(FrameMessage(0), {}));
  outbox.RequestFinish(absl::OkStatus(), true);
  FakeWriter writer;
  outbox.Attach(&writer);  // attaching starts the pending write
  EXPECT_EQ(writer.written.size(), 1u);
}

}  // namespace
}  // namespace stylemotion::server
