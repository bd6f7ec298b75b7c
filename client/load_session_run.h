// One session (or crowd character) of a stylemotion-loadtest run: its plan,
// what the driver loop did with it, and what its callbacks measured. Internal
// to the load tester (client/load_driver.cc).
//
// Crowd mode (Options::characters_per_stream > 1): a stream's first run opens
// the call and owns `session`; the stream's other runs are characters added
// to it (AddCharacter), with `stream` pointing at that first run. The first
// run's callbacks route each frame and event to the run its character_id
// names.
#ifndef STYLEMOTION_CLIENT_LOAD_SESSION_RUN_H_
#define STYLEMOTION_CLIENT_LOAD_SESSION_RUN_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "client/client.h"
#include "client/types.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client::loadtest::internal {

struct SessionRun {
  int index = 0;
  int channel = 0;
  // Crowds: "" for a stream's own session, else the character's id.
  std::string character_id;
  // The run that owns the call this run's frames come on (this run itself
  // when it is a stream's own session).
  SessionRun* stream = this;
  // The stream's own run only: its characters by id, filled before the call
  // opens and fixed after (the callbacks read it without a lock).
  std::map<std::string, SessionRun*> characters;

  absl::Time planned_open;
  std::optional<absl::Time> disconnect_at;
  absl::Time next_style = absl::InfiniteFuture();
  // End of the time it was meant to stream (disconnect or end of the run).
  absl::Time stream_end;

  // Driver thread only.
  bool opened = false;
  bool ended = false;
  bool paused = false;
  bool cancelled_on_purpose = false;
  bool cancelled_at_end = false;
  std::optional<absl::Status> open_error;
  absl::Status final_status;

  // Written by the callbacks (gRPC threads), read by the driver.
  mutable absl::Mutex mu;
  absl::Time open_time ABSL_GUARDED_BY(mu);
  bool got_first ABSL_GUARDED_BY(mu) = false;
  absl::Time first_arrival ABSL_GUARDED_BY(mu);
  // Earliest estimate of when the schedule began, relative to first_arrival:
  // min over frames of (arrival - first_arrival - index / fps - lateness).
  double origin ABSL_GUARDED_BY(mu) = 0;
  uint64_t next_index ABSL_GUARDED_BY(mu) = 0;
  int64_t frames ABSL_GUARDED_BY(mu) = 0;
  int64_t missing ABSL_GUARDED_BY(mu) = 0;
  // arrival - first_arrival - index / fps, per frame.
  std::vector<double> offsets ABSL_GUARDED_BY(mu);
  std::vector<double> server_lateness ABSL_GUARDED_BY(mu);
  int64_t held_back ABSL_GUARDED_BY(mu) = 0;
  int64_t backpressure_events ABSL_GUARDED_BY(mu) = 0;
  int64_t style_acks ABSL_GUARDED_BY(mu) = 0;
  // The latest style update not yet seen in a frame: when SetStyle sent it,
  // and the frame its KIND_STYLE_UPDATED event said it applies from (once
  // that event came). A newer update replaces it (one measurement is lost).
  std::optional<absl::Time> style_sent ABSL_GUARDED_BY(mu);
  std::optional<uint64_t> style_from ABSL_GUARDED_BY(mu);
  // Acknowledgements come in the order sent; only the latest update's ack
  // (acks == updates sent) names its frame. (A dropped ack stops the
  // measurements of that session rather than mismatching them.)
  int64_t styles_sent ABSL_GUARDED_BY(mu) = 0;
  // SetStyle to the arrival of that frame, per update.
  std::vector<double> style_latency ABSL_GUARDED_BY(mu);
  // A character's end on a stream that goes on: KIND_CHARACTER_REJECTED or
  // KIND_CHARACTER_ENDED, as the status its message names.
  std::optional<absl::Status> character_end ABSL_GUARDED_BY(mu);

  // Last, so it is destroyed (cancelled and awaited) before the fields its
  // callbacks touch. Null for a crowd character (it is on stream->session).
  std::unique_ptr<LiveSession> session;

  bool is_character() const { return stream != this; }
  // The run a frame or event of this run's call belongs to.
  SessionRun* Route(const std::string& id);

  void NoteStyleSent(absl::Time when) ABSL_LOCKS_EXCLUDED(mu);
  void NoteStyleNotSent() ABSL_LOCKS_EXCLUDED(mu);
  void OnFrame(const v1::Frame& frame, double fps) ABSL_LOCKS_EXCLUDED(mu);
  void OnEvent(const v1::SessionEvent& event) ABSL_LOCKS_EXCLUDED(mu);
  std::optional<absl::Status> CharacterEnd() const ABSL_LOCKS_EXCLUDED(mu);
};

// One or two styles (weights 0.2-0.8 and the rest) drawn from `styles`.
StyleWeights RandomStyle(const std::vector<std::string>& styles,
                         int styles_per_session, std::mt19937_64& rng);
absl::Duration Uniform(std::mt19937_64& rng, absl::Duration lo,
                       absl::Duration hi);

}  // namespace stylemotion::client::loadtest::internal

#endif  // STYLEMOTION_CLIENT_LOAD_SESSION_RUN_H_
