// The frame pacer releases held frames at their due times, in time order,
// and finishes what is pending before it stops.
#include "server/frame_pacer.h"

#include <memory>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "server/monotonic_clock.h"

namespace stylemotion::server {
namespace {

namespace v1 = ::stylemotion::v1;

// Completes every write at once and records when each frame was written.
class TimedWriter : public StreamWriter {
 public:
  explicit TimedWriter(std::shared_ptr<Outbox> outbox)
      : outbox_(std::move(outbox)) {}
  void StartWriteMessage(const v1::SessionResponse* message) override {
    {
      absl::MutexLock lock(&mu_);
      writes_.push_back({message->frame().index(), MonotonicNow()});
    }
    outbox_->OnWriteDone(true);
  }
  void FinishStream(const absl::Status& status) override {
    absl::MutexLock lock(&mu_);
    finished_ = true;
  }
  struct Write {
    uint64_t index;
    absl::Time at;
  };
  std::vector<Write> writes() const {
    absl::MutexLock lock(&mu_);
    return writes_;
  }
  bool finished() const {
    absl::MutexLock lock(&mu_);
    return finished_;
  }

 private:
  std::shared_ptr<Outbox> outbox_;
  mutable absl::Mutex mu_;
  std::vector<Write> writes_;
  bool finished_ = false;
};

v1::SessionResponse FrameMessage(uint64_t index) {
  v1::SessionResponse response;
  response.mutable_frame()->set_index(index);
  return response;
}

TEST(FramePacer, ReleasesEachHeldFrameNoEarlierThanItsDueTime) {
  auto outbox =
      std::make_shared<Outbox>(Outbox::Options{8, 2, nullptr}, MonotonicNow());
  TimedWriter writer(outbox);
  outbox->Attach(&writer);
  FramePacer pacer;
  pacer.Start();
  const absl::Time start = MonotonicNow();
  std::vector<absl::Time> due;
  for (int i = 0; i < 4; ++i) {
    // Far enough ahead that a stalled test thread still pushes them early.
    due.push_back(start + absl::Milliseconds(300 + 30 * i));
    ASSERT_TRUE(outbox->PushFrame(FrameMessage(i), due.back(), true));
  }
  // Scheduled out of order: the pacer sorts them.
  for (int i = 3; i >= 0; --i) pacer.At(due[i], outbox);
  EXPECT_TRUE(writer.writes().empty());
  pacer.Stop();  // makes the pending releases first
  const std::vector<TimedWriter::Write> writes = writer.writes();
  ASSERT_EQ(writes.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(writes[i].index, static_cast<uint64_t>(i));
    EXPECT_GE(writes[i].at, due[i]) << "frame " << i << " left early";
  }
  EXPECT_EQ(pacer.pending(), 0);
  outbox->Detach();
}

TEST(FramePacer, AnEarlierReleaseWakesItSooner) {
  auto late =
      std::make_shared<Outbox>(Outbox::Options{8, 2, nullptr}, MonotonicNow());
  auto soon =
      std::make_shared<Outbox>(Outbox::Options{8, 2, nullptr}, MonotonicNow());
  TimedWriter late_writer(late), soon_writer(soon);
  late->Attach(&late_writer);
  soon->Attach(&soon_writer);
  FramePacer pacer;
  pacer.Start();
  const absl::Time now = MonotonicNow();
  const absl::Time late_due = now + absl::Milliseconds(1500);
  ASSERT_TRUE(late->PushFrame(FrameMessage(1), late_due, true));
  pacer.At(late_due, late);
  absl::SleepFor(absl::Milliseconds(10));  // the pacer sleeps until late_due
  const absl::Time soon_due = MonotonicNow() + absl::Milliseconds(300);
  ASSERT_TRUE(soon->PushFrame(FrameMessage(2), soon_due, true));
  ASSERT_TRUE(soon_writer.writes().empty());  // held, not written by the push
  pacer.At(soon_due, soon);
  while (soon_writer.writes().empty() && MonotonicNow() < late_due)
    absl::SleepFor(absl::Milliseconds(2));
  ASSERT_EQ(soon_writer.writes().size(), 1u);
  EXPECT_GE(soon_writer.writes()[0].at, soon_due);
  EXPECT_LT(soon_writer.writes()[0].at, late_due) << "it slept through";
  EXPECT_TRUE(late_writer.writes().empty());
  // A finished outbox's release is harmless.
  late->RequestFinish(absl::OkStatus(), /*drain=*/false);
  pacer.Stop();
  EXPECT_TRUE(late_writer.writes().empty());
  late->Detach();
  soon->Detach();
}

}  // namespace
}  // namespace stylemotion::server
