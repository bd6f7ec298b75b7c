// A live session that outlives its server. When the stream ends because the
// server drains (KIND_DRAINING, then UNAVAILABLE) or the connection is lost,
// it opens the session again on the next server of a list, seeded with the
// last frames received (Seed.continue_frames: the root goes on from where
// they end), with the style in effect, what is left of a transition, the goal
// in effect and the timed updates still ahead, and numbers frames on from
// where it left off. docs/deploy.md says how sessions move when servers go.
//
//   client::ResumableSession::Options options;
//   options.servers = {"10.0.0.1:50051", "10.0.0.2:50051"};
//   options.session.model_id = "default_hfcrbm";
//   options.session.style = {{"march", 1.0f}};
//   // StatusOr<unique_ptr<ResumableSession>>, once a server has started it:
//   auto session = client::ResumableSession::Open(options);
//   v1::Frame frame;
//   while ((*session)->NextFrame(&frame, absl::Seconds(1))) { ... }
//
// Pull mode: one thread takes frames with NextFrame, which is also where a
// switch happens (it then blocks for up to open_timeout per server tried);
// SetStyle, SetGoal and the controls may come from any thread. Crowd
// characters are not resumed (use one ResumableSession per character).
#ifndef STYLEMOTION_CLIENT_RESUMABLE_SESSION_H_
#define STYLEMOTION_CLIENT_RESUMABLE_SESSION_H_

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "client/client.h"
#include "client/update_log.h"

namespace stylemotion::client {

class ResumableSession {
 public:
  struct Options {
    // host:port of every server that can serve the session, tried in turn
    // from the first (the next one after a loss).
    std::vector<std::string> servers;
    ClientOptions client;  // every server's
    // The session; pull mode (on_frame unset). on_event, if set, gets the
    // events of every server's session, frame indices on this timeline.
    LiveSession::Options session;
    // How long one server has to start the session.
    absl::Duration open_timeout = absl::Seconds(2);
    // How long to keep trying the servers in turn after a loss (or at the
    // start) before the session ends with the last server's error.
    absl::Duration resume_deadline = absl::Seconds(10);
  };

  // Starts the session on the first server that accepts it; blocks until
  // one has (SessionStarted) or every one failed within resume_deadline.
  static absl::StatusOr<std::unique_ptr<ResumableSession>> Open(
      Options options);

  ~ResumableSession();
  ResumableSession(const ResumableSession&) = delete;
  ResumableSession& operator=(const ResumableSession&) = delete;

  // The first server's SessionStarted.
  const v1::SessionStarted& started() const { return first_started_; }

  // The next frame (indices and times continue across servers). False on
  // timeout, or once the session has ended and every frame has been taken
  // (finished() true; Await() says how).
  bool NextFrame(v1::Frame* frame, absl::Duration timeout);
  bool finished() const;

  // As LiveSession's; at_frame on this session's timeline. They are kept
  // and sent again to the next server while they still matter.
  absl::Status SetStyle(const StyleWeights& weights,
                        absl::Duration transition = absl::ZeroDuration(),
                        uint64_t at_frame = 0);
  absl::Status SetGoal(const v1::LocomotionGoal& goal, uint64_t at_frame = 0);
  absl::Status Pause();
  absl::Status Resume();
  absl::Status Close();
  void Cancel();

  // Once finished: OK at the frame limit or after Close, CANCELLED after
  // Cancel, otherwise the error that could not be resumed.
  absl::Status Await();

  // Events not taken yet (without Options::session.on_event; the last 1024).
  std::vector<v1::SessionEvent> TakeEvents();
  uint64_t frames_received() const;
  // How many times the session moved to another server, and where it is.
  int resumes() const;
  std::string server() const;

 private:
  explicit ResumableSession(Options options);

  // One server's session; `generation` counts them.
  struct Stream {
    std::unique_ptr<LiveSession> live;
    int server = 0;
    uint64_t first_index = 0;  // this timeline's index of its frame 0
    v1::SessionStarted started;
  };

  // Opens `session` on the servers from `first_server` on, in turn, until
  // one starts or the deadline passes; `plan` goes right after each open.
  absl::StatusOr<Stream> OpenSomewhere(int first_server,
                                       LiveSession::Options session,
                                       uint64_t first_index,
                                       const std::vector<SessionUpdate>& plan);
  // The next stream's options (without on_event, set per attempt).
  LiveSession::Options StreamOptions(bool resume)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // After `status` ended the current stream: opens the next one, or ends
  // the session (false).
  bool Switch(const absl::Status& status);
  void OnEvent(uint64_t generation, v1::SessionEvent event);
  void Deliver(v1::Frame* frame);
  // Sends `update` to the current stream and logs it.
  absl::Status SendLocked(const SessionUpdate& update)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Sends `update` to `live`, whose frame 0 is `first_index` on this
  // timeline (at_frame made its own).
  static absl::Status SendTo(LiveSession& live, uint64_t first_index,
                             const SessionUpdate& update);

  const Options options_;
  std::vector<std::unique_ptr<StyleMotionClient>> clients_;
  v1::SessionStarted first_started_;
  uint64_t frame_limit_ = 0;  // the whole session's (the first server's)
  int seed_needed_ = 0;       // the model's ModelInfo.seed_frames

  mutable absl::Mutex mu_;
  Stream current_ ABSL_GUARDED_BY(mu_);
  uint64_t generation_ ABSL_GUARDED_BY(mu_) = 0;
  // The first index of the stream of generation_ (set before it opens).
  uint64_t stream_first_index_ ABSL_GUARDED_BY(mu_) = 0;
  // Answers of the stream of generation_ to its plan, not passed on: the
  // caller had them from the server before.
  int plan_styles_unanswered_ ABSL_GUARDED_BY(mu_) = 0;
  int plan_goals_unanswered_ ABSL_GUARDED_BY(mu_) = 0;
  bool switching_ ABSL_GUARDED_BY(mu_) = false;
  bool draining_ ABSL_GUARDED_BY(mu_) = false;  // the current server drains
  bool paused_ ABSL_GUARDED_BY(mu_) = false;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  bool cancelled_ ABSL_GUARDED_BY(mu_) = false;
  bool done_ ABSL_GUARDED_BY(mu_) = false;
  absl::Status final_status_ ABSL_GUARDED_BY(mu_);
  int resumes_ ABSL_GUARDED_BY(mu_) = 0;
  UpdateLog log_ ABSL_GUARDED_BY(mu_);
  // Updates asked for while a switch was opening the next stream.
  std::vector<SessionUpdate> held_ ABSL_GUARDED_BY(mu_);
  // The last frames received (native channels): the next server's seed.
  std::deque<v1::PoseFrame> seed_ ABSL_GUARDED_BY(mu_);
  // The last frame's weights in effect (empty before the first frame).
  google::protobuf::RepeatedPtrField<v1::StyleWeight> last_style_
      ABSL_GUARDED_BY(mu_);
  uint64_t next_index_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t frames_received_ ABSL_GUARDED_BY(mu_) = 0;
  std::deque<v1::SessionEvent> events_ ABSL_GUARDED_BY(mu_);
  // Finished streams, destroyed with the session (never from a callback).
  std::vector<std::unique_ptr<LiveSession>> retired_ ABSL_GUARDED_BY(mu_);
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_RESUMABLE_SESSION_H_
