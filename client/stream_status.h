// What the `stylemotion` CLI prints: a stream's live display (frame rate over
// the last second, lateness and the style in effect: StreamStats), a status
// line on stderr that log lines do not garble (StatusLine), the log of what
// a stream sends, and the model listing.
#ifndef STYLEMOTION_CLIENT_STREAM_STATUS_H_
#define STYLEMOTION_CLIENT_STREAM_STATUS_H_

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "client/client.h"
#include "client/goal_schedule.h"
#include "client/percentile.h"
#include "client/style_schedule.h"
#include "client/style_sender.h"
#include "client/waypoint_course.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

namespace v1 = ::stylemotion::v1;

// "march=0.50,quickwalk=0.50": the frame's style in effect.
std::string FormatFrameStyle(const v1::Frame& frame);

// The live status line: measured fps over the last second, lateness, style.
class StreamStats {
 public:
  void Add(const v1::Frame& frame, absl::Time arrival) {
    if (frames_ == 0) first_arrival_ = arrival;
    last_arrival_ = arrival;
    ++frames_;
    recent_.push_back(arrival);
    while (recent_.size() > 1 && arrival - recent_.front() > absl::Seconds(1)) {
      recent_.pop_front();
    }
    lateness_.push_back(frame.lateness_seconds());
    max_lateness_ = std::max(max_lateness_, frame.lateness_seconds());
    style_ = FormatFrameStyle(frame);
    time_seconds_ = frame.time_seconds();
  }

  double RecentFps() const {
    if (recent_.size() < 2) return 0.0;
    return (recent_.size() - 1) /
           absl::ToDoubleSeconds(recent_.back() - recent_.front());
  }
  double OverallFps() const {
    if (frames_ < 2) return 0.0;
    return (frames_ - 1) /
           absl::ToDoubleSeconds(last_arrival_ - first_arrival_);
  }
  uint64_t frames() const { return frames_; }
  double LatenessP50() const { return Percentile(lateness_, 50); }
  double MaxLateness() const { return max_lateness_; }
  double wall_seconds() const {
    return frames_ ? absl::ToDoubleSeconds(last_arrival_ - first_arrival_)
                   : 0.0;
  }

  std::string Line(uint64_t frame_limit, bool fast, uint64_t held_back) const {
    std::string line =
        absl::StrFormat("t %6.2fs  frames %d", time_seconds_, frames_);
    if (frame_limit > 0) absl::StrAppend(&line, "/", frame_limit);
    absl::StrAppendFormat(&line, "  fps %5.1f", RecentFps());
    if (fast) {
      absl::StrAppend(&line, "  late -");
    } else {
      absl::StrAppendFormat(&line, "  late p50 %.1fms max %.1fms",
                            1e3 * LatenessP50(), 1e3 * max_lateness_);
    }
    if (held_back > 0) absl::StrAppend(&line, "  held back ", held_back);
    absl::StrAppend(&line, "  style ", style_);
    return line;
  }

 private:
  uint64_t frames_ = 0;
  absl::Time first_arrival_;
  absl::Time last_arrival_;
  std::deque<absl::Time> recent_;
  std::vector<double> lateness_;
  double max_lateness_ = 0.0;
  std::string style_;
  double time_seconds_ = 0.0;
};

// The live line on stderr.
class StatusLine {
 public:
  explicit StatusLine(bool enabled)
      : enabled_(enabled), tty_(isatty(fileno(stderr)) != 0) {}

  // Rewrites the line ~4x/s on a terminal, or prints one line per second
  // otherwise.
  void MaybeShow(const std::string& text, absl::Time now) {
    if (!enabled_ || now < next_) return;
    next_ = now + (tty_ ? absl::Milliseconds(250) : absl::Seconds(1));
    if (tty_) {
      std::fprintf(stderr, "\r%s\033[K", text.c_str());
      shown_ = true;
    } else {
      std::fprintf(stderr, "%s\n", text.c_str());
    }
    std::fflush(stderr);
  }
  // Prints a log line without mixing it into the status line.
  void Log(const std::string& text) {
    Clear();
    std::fprintf(stderr, "%s\n", text.c_str());
    next_ = absl::InfinitePast();
  }
  void Clear() {
    if (shown_) std::fprintf(stderr, "\r\033[K");
    shown_ = false;
  }

 private:
  bool enabled_;
  bool tty_;
  bool shown_ = false;
  absl::Time next_ = absl::InfinitePast();
};

// `stylemotion models`: one model's entry on stdout; `full` (DescribeModel's,
// or null) adds its skeleton.
void PrintModelInfo(const v1::ModelInfo& model, const v1::ModelInfo* full);

// The session's opening lines on stderr: what it runs and its schedule.
void PrintStarted(const v1::SessionStarted& started, bool fast,
                  const StyleSchedule& schedule);

// Logs what the style sender did with one key.
void LogSent(const ScheduledStyleSender::Sent& sent, StatusLine* status_line);

// Sends the timed stops and starts due on this frame, logging each; cancels
// the session if a send fails (the stream has ended).
void SendGoalKeys(LiveSession& session, const v1::Frame& frame,
                  ScheduledGoalSender* sender, StatusLine* status_line);

// Logs goal events (arrived, rejected, stopped, started) and walks `course`
// on: the next point when `frame` (the frame just read, or null) reached the
// current one.
void FollowCourse(LiveSession& session, const v1::Frame* frame,
                  std::optional<WaypointCourse>* course,
                  StatusLine* status_line);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_STREAM_STATUS_H_
