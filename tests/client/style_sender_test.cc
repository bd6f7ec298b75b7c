// ScheduledStyleSender's timing on a frame clock: keys go out a lead ahead of
// their frame, at most max_in_flight wait at once, and keys past the session's
// last frame are reported, not sent. (The CLI tests run it against a real
// server.)
#include "client/style_sender.h"

#include <vector>

#include "gtest/gtest.h"

namespace stylemotion::client {
namespace {

constexpr double kFps = 30;

struct Update {
  uint64_t at_frame;
  absl::Duration transition;
};

StyleSchedule EveryHalfSecond(int keys) {
  StyleSchedule schedule;
  for (int k = 0; k < keys; ++k) {
    StyleKeyframe key;
    key.at = absl::Milliseconds(500 * k);
    key.weights = {{"march", 1.0}};
    key.transition = absl::Milliseconds(100 * k);
    schedule.push_back(key);
  }
  return schedule;
}

// Plays frames 0..frames-1; every update the sender makes is accepted.
std::vector<std::pair<uint64_t, Update>> Play(ScheduledStyleSender* sender,
                                              int frames) {
  std::vector<std::pair<uint64_t, Update>> sent;
  for (int t = 0; t < frames; ++t) {
    auto send = [&](const StyleWeights&, absl::Duration transition,
                    uint64_t at_frame) {
      sent.push_back({static_cast<uint64_t>(t), {at_frame, transition}});
      return absl::OkStatus();
    };
    sender->OnFrame(t, t / kFps, send);
  }
  return sent;
}

TEST(FrameOfKey, IsTheFirstFrameAtOrAfterTheKey) {
  EXPECT_EQ(FrameOfKey(absl::ZeroDuration(), kFps), 0u);
  EXPECT_EQ(FrameOfKey(absl::Seconds(1), kFps), 30u);
  EXPECT_EQ(FrameOfKey(absl::Milliseconds(1010), kFps), 31u);
  EXPECT_EQ(FrameOfKey(absl::Hours(1e10), kFps), 1000000000000000u);
}

TEST(ScheduledStyleSender, SendsEachKeyOneSecondAheadTimedToItsFrame) {
  const StyleSchedule schedule = EveryHalfSecond(5);  // 0, 0.5, ..., 2 s
  ScheduledStyleSender sender(schedule, kFps, /*frame_limit=*/0);
  const auto sent = Play(&sender, 90);
  ASSERT_EQ(sent.size(), 4u);  // key 0 is the opening style
  for (size_t k = 0; k < sent.size(); ++k) {
    const uint64_t at_frame = 15 * (k + 1);
    EXPECT_EQ(sent[k].second.at_frame, at_frame);
    EXPECT_EQ(sent[k].second.transition, absl::Milliseconds(100 * (k + 1)));
    // Sent on the first frame within a second of it.
    EXPECT_EQ(sent[k].first, at_frame > 30 ? at_frame - 30 : 0) << k;
  }
  EXPECT_TRUE(sender.done());
}

TEST(ScheduledStyleSender, KeepsAtMostMaxInFlightWaiting) {
  StyleSchedule schedule = EveryHalfSecond(1);
  for (int k = 1; k <= 20; ++k) {  // a key every frame from frame 1
    StyleKeyframe key;
    key.at = absl::Seconds(k / kFps);
    key.weights = {{"march", 1.0}};
    schedule.push_back(key);
  }
  ScheduledStyleSender::Options options;
  options.max_in_flight = 8;
  ScheduledStyleSender sender(schedule, kFps, 0, options);
  int frame_zero_sends = 0, total = 0;
  for (int t = 0; t < 40; ++t) {
    auto send = [&](const StyleWeights&, absl::Duration, uint64_t at_frame) {
      EXPECT_GT(at_frame, static_cast<uint64_t>(t) - (t > 0 ? 1 : 0));
      frame_zero_sends += t == 0;
      ++total;
      return absl::OkStatus();
    };
    sender.OnFrame(t, t / kFps, send);
  }
  EXPECT_EQ(frame_zero_sends, 8);  // the cap, though all 20 are due
  EXPECT_EQ(total, 20);
}

TEST(ScheduledStyleSender, ReportsKeysPastTheLastFrameWithoutSending) {
  const StyleSchedule schedule = EveryHalfSecond(4);  // keys at 0.5, 1, 1.5 s
  ScheduledStyleSender sender(schedule, kFps, /*frame_limit=*/30);
  int sends = 0;
  std::vector<ScheduledStyleSender::Sent> reported;
  for (int t = 0; t < 30; ++t) {
    auto send = [&](const StyleWeights&, absl::Duration, uint64_t) {
      ++sends;
      return absl::OkStatus();
    };
    for (auto& r : sender.OnFrame(t, t / kFps, send)) reported.push_back(r);
  }
  ASSERT_EQ(reported.size(), 3u);
  EXPECT_EQ(sends, 1);  // only frame 15 is before frame 30
  EXPECT_TRUE(reported[0].status.ok());
  EXPECT_EQ(reported[1].status.code(), absl::StatusCode::kOutOfRange);
  EXPECT_NE(reported[1].status.message().find("past the session's last frame"),
            std::string::npos);
}

TEST(ScheduledStyleSender, AFailedSendIsReportedAndNotCountedInFlight) {
  const StyleSchedule schedule = EveryHalfSecond(3);
  ScheduledStyleSender sender(schedule, kFps, 0);
  auto refuse = [](const StyleWeights&, absl::Duration, uint64_t) {
    return absl::InvalidArgumentError("refused");
  };
  const auto reported = sender.OnFrame(0, 0, refuse);
  ASSERT_EQ(reported.size(), 2u);  // 0.5 s and 1 s are both within the lead
  EXPECT_EQ(reported[0].status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(sender.done());
}

}  // namespace
}  // namespace stylemotion::client
