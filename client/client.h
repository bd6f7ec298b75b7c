// StyleMotion C++ client library: model discovery, bakes and live sessions
// against a stylemotion-server (proto/stylemotion/v1/animation.proto).
//
//   client::StyleMotionClient client("127.0.0.1:50051");
//   absl::StatusOr<std::vector<v1::ModelInfo>> models = client.ListModels();
//
//   client::LiveSession::Options options;
//   options.model_id = "default_hfcrbm";
//   options.style = {{"march", 1.0f}};
//   options.frame_limit = 300;
//   // StatusOr<unique_ptr<LiveSession>>:
//   auto session = client.OpenSession(options);
//   v1::Frame frame;
//   while ((*session)->NextFrame(&frame, absl::Seconds(1))) {
//     if (frame.index() == 150) (*session)->SetStyle({{"quickwalk", 1.0f}});
//   }
//   // OK at the frame limit:
//   absl::Status status = (*session)->Await();
//
// Threading: every method of StyleMotionClient and LiveSession is thread-safe.
// A live session is one gRPC callback-API bidi stream (a ClientBidiReactor);
// the library starts no thread of its own, callbacks run on gRPC's small
// callback thread pool.
#ifndef STYLEMOTION_CLIENT_CLIENT_H_
#define STYLEMOTION_CLIENT_CLIENT_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "client/locomotion_goals.h"
#include "client/style_schedule.h"
#include "grpcpp/channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/status.h"
#include "stylemotion/v1/animation.grpc.pb.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

// grpc::Status -> absl::Status with the same code and message (the codes are
// the same google.rpc codes).
absl::Status FromGrpcStatus(const grpc::Status& status);

// "NOT_FOUND: unknown model 'x'" (the gRPC code name, then the message).
std::string StatusToString(const absl::Status& status);

struct ClientOptions {
  // Deadline of ListModels and DescribeModel.
  absl::Duration rpc_timeout = absl::Seconds(10);
  // Deadline of Bake (a long clip with many Gibbs iterations takes a while).
  absl::Duration bake_timeout = absl::Minutes(5);
  // Largest response accepted (a baked clip with world positions is a few
  // MB/min).
  int max_receive_message_bytes = 256 << 20;
  // For the constructor that takes a target: the channel's credentials (TLS:
  // tls_credentials.h); null: plaintext.
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  // With TLS: the name the server's certificate must carry, when it is not
  // the target's host (connecting by IP to a certificate for a DNS name).
  std::string tls_server_name;
  // A server with --auth_tokens_file: sent as "authorization: Bearer TOKEN"
  // on every call (empty: none).
  std::string bearer_token;
};

// What Bake sends; see BakeRequest in the proto. The schedule's first key is at
// 0.
struct BakeOptions {
  std::string model_id;
  StyleSchedule schedule;
  absl::Duration duration = absl::Seconds(10);
  v1::InterpolationMode mode = v1::INTERPOLATION_MODE_UNSPECIFIED;
  std::string seed_clip;  // empty: the server's default
  int seed_offset = 0;
  std::optional<uint64_t> rng_seed;  // unset: the server picks (reported back)
  v1::CoordinateSystem coordinates = v1::COORDINATE_SYSTEM_NATIVE;
  bool include_exp_map = false;
  bool include_world_positions = false;
  int gibbs_iterations = 0;        // 0: the model's default
  bool raw_motion = false;         // true: no foot-contact cleanup
  bool hold_planted_feet = false;  // the cleanup's leg stage too
  v1::Rig rig = v1::RIG_MODEL;     // RIG_HUMANOID: T-pose humanoid bones
  // Locomotion goals by time since the start (WalkTo, WalkAlong, WalkOn), in
  // increasing time order.
  std::vector<std::pair<absl::Duration, v1::LocomotionGoal>> goals;
};

// Checks a BakeOptions before it is sent; the message names the field.
// Weights as the protocol's StyleWeight list, in name order.
void AddStyleWeights(const StyleWeights& weights,
                     google::protobuf::RepeatedPtrField<v1::StyleWeight>* out);

absl::Status Validate(const BakeOptions& options);
// The request Bake sends for `options` (exposed for tests and tools).
v1::BakeRequest ToBakeRequest(const BakeOptions& options);

namespace internal {
class SessionReactor;
}  // namespace internal

// One live session: a bidi stream of SessionRequest / SessionResponse.
//
// Frames arrive either through Options::on_frame (callback mode) or through
// NextFrame() (pull mode, the default). In pull mode at most
// Options::max_queued_frames frames wait in the session; while the queue is
// full the library stops reading, so gRPC flow control pushes back on the
// server (which holds generation back in real time, and reports it with a
// KIND_BACKPRESSURE event). A pull-mode caller must therefore keep calling
// NextFrame() until it returns false with finished() true (or call Cancel());
// otherwise a long session never ends.
//
// The call ends with OK when the frame limit is reached or after Close(), and
// with the server's error status otherwise (Await()).
class LiveSession {
 public:
  using FrameCallback = std::function<void(const v1::Frame&)>;
  using EventCallback = std::function<void(const v1::SessionEvent&)>;

  struct Options {
    std::string model_id;
    StyleWeights style;  // the opening weights
    v1::InterpolationMode mode = v1::INTERPOLATION_MODE_UNSPECIFIED;
    std::string seed_clip;  // empty: the server's default
    int seed_offset = 0;
    std::vector<v1::PoseFrame> seed_frames;  // when set, seed_clip is ignored
    // The motion goes on from seed_frames: its root starts where they end
    // (Seed.continue_frames; ResumableSession resumes with it).
    bool continue_seed_frames = false;
    v1::Pacing pacing = v1::PACING_REAL_TIME;
    uint64_t frame_limit = 0;  // 0: the server's maximum
    std::optional<uint64_t> rng_seed;
    v1::CoordinateSystem coordinates = v1::COORDINATE_SYSTEM_NATIVE;
    bool include_exp_map = false;
    bool include_world_positions = false;
    int gibbs_iterations = 0;        // 0: the model's default
    bool raw_motion = false;         // true: no foot-contact cleanup
    bool hold_planted_feet = false;  // the cleanup's leg stage too
    v1::Rig rig = v1::RIG_MODEL;     // RIG_HUMANOID: T-pose humanoid bones
    // Where the walk goes from the start (WalkTo, WalkAlong); unset: where
    // the model walks, heading held.
    std::optional<v1::LocomotionGoal> goal;
    // Deadline of the whole call; infinite by default.
    absl::Duration deadline = absl::InfiniteDuration();

    // Callback mode. Called on a gRPC callback thread, one frame at a time, in
    // order; the next frame is not read until it returns. It must not block for
    // long and must not destroy the session; it may call
    // SetStyle/Pause/Resume/Close/Cancel.
    FrameCallback on_frame;
    // Events (style updated, paused, backpressure...), same thread rules. In
    // pull mode without a callback, events are kept for TakeEvents() (the last
    // 1024).
    EventCallback on_event;
    // Pull mode: frames buffered before the library stops reading (>= 1).
    int max_queued_frames = 64;
  };

  // Blocks: cancels the call if it is still running and waits for it to end. Do
  // not destroy a session from one of its own callbacks.
  ~LiveSession();
  LiveSession(const LiveSession&) = delete;
  LiveSession& operator=(const LiveSession&) = delete;

  // The server's SessionStarted (session id, fps, frame limit, rng seed,
  // skeleton in the session's coordinates). Returns the call's error if it
  // ended before starting, DEADLINE_EXCEEDED after `timeout`.
  absl::StatusOr<v1::SessionStarted> WaitStarted(absl::Duration timeout);

  // Pull mode: the next frame. False on timeout, or once the stream has ended
  // and every frame has been taken (then finished() is true). Always false in
  // callback mode.
  bool NextFrame(v1::Frame* frame, absl::Duration timeout);
  // The stream has ended and no frame is left to take.
  bool finished() const;

  // Sends a style update: from the weights in effect, linearly to `weights`
  // over `transition` (0: from the next frame). With `at_frame` > 0 the
  // update is timed: it applies from that frame index (the next frame if that
  // one was already generated), wherever the server is when it arrives, so a
  // change can land on a frame of the client's own timeline (proto
  // StyleUpdate.at_frame). FAILED_PRECONDITION once the session has ended or
  // was closed; INVALID_ARGUMENT for bad weights. The server's answer is a
  // KIND_STYLE_UPDATED event naming the first frame it applies to, or an error
  // that ends the call.
  // `character_id`: a crowd character's (AddCharacter); "" the session's own.
  absl::Status SetStyle(const StyleWeights& weights,
                        absl::Duration transition = absl::ZeroDuration(),
                        uint64_t at_frame = 0,
                        const std::string& character_id = "");
  // Sends a locomotion goal (WalkTo, WalkAlong, WalkOn below), timed with
  // `at_frame` like SetStyle. The server answers KIND_GOAL_ACCEPTED (and
  // KIND_GOAL_ARRIVED when a walk_to point is reached), or ends the call:
  // INVALID_ARGUMENT for a bad goal, FAILED_PRECONDITION for a raw_motion
  // session. Here: INVALID_ARGUMENT for a goal with no target.
  absl::Status SetGoal(const v1::LocomotionGoal& goal, uint64_t at_frame = 0,
                       const std::string& character_id = "");
  // Crowds: another character on this stream, a session of its own
  // (`options`' model, style, seed, goal, frame options; the stream's pacing).
  // Its SessionStarted, frames and events arrive on this stream with its
  // character_id; a refusal is a KIND_CHARACTER_REJECTED event.
  absl::Status AddCharacter(const std::string& character_id,
                            const Options& options);
  absl::Status RemoveCharacter(const std::string& character_id);
  // The characters' SessionStarted messages received and not taken yet.
  std::vector<v1::SessionStarted> TakeCharacterStarts();
  // Stops generating (time keeps running) / continues; pacing restarts from
  // now.
  absl::Status Pause();
  absl::Status Resume();
  // Asks the server to end the session with OK after the frames already queued.
  // Later SetStyle/Pause/Resume/Close fail with FAILED_PRECONDITION.
  absl::Status Close();
  // Cancels the call now (the server frees the session at once); Await() then
  // returns CANCELLED. Frames already queued can still be taken.
  void Cancel();

  // Blocks until the call has ended; its final status (OK at the frame limit or
  // after Close, CANCELLED after Cancel, the server's error otherwise).
  absl::Status Await();
  // Like Await, but gives up after `timeout` (std::nullopt).
  std::optional<absl::Status> AwaitFor(absl::Duration timeout);

  // Events received so far and not taken yet (pull mode without on_event).
  std::vector<v1::SessionEvent> TakeEvents();
  // Frames received (callback or queue) so far.
  uint64_t frames_received() const;
  // The server's running total of frame periods held back for a slow reader.
  uint64_t frames_held_back() const;

 private:
  friend class StyleMotionClient;
  explicit LiveSession(std::unique_ptr<internal::SessionReactor> reactor);

  std::unique_ptr<internal::SessionReactor> reactor_;
};

// Checks LiveSession::Options before a call is made; the message names the
// field.
absl::Status Validate(const LiveSession::Options& options);
// The open message for `options` (exposed for tests and tools).
v1::SessionRequest ToOpenRequest(const LiveSession::Options& options);

class StyleMotionClient {
 public:
  // An insecure channel to `target`, e.g. "127.0.0.1:50051" (connects lazily).
  explicit StyleMotionClient(const std::string& target,
                             const ClientOptions& options = {});
  // Uses an existing channel.
  explicit StyleMotionClient(std::shared_ptr<grpc::Channel> channel,
                             const ClientOptions& options = {});

  // All models, without skeletons.
  absl::StatusOr<std::vector<v1::ModelInfo>> ListModels() const;
  // One model with its skeleton; NOT_FOUND for an unknown id.
  absl::StatusOr<v1::ModelInfo> DescribeModel(
      const std::string& model_id) const;
  // A whole clip.
  absl::StatusOr<v1::BakeResponse> Bake(const BakeOptions& options) const;

  // Validates `options`, then starts the call (returns before the server
  // answers; use WaitStarted). The session may outlive this client object.
  absl::StatusOr<std::unique_ptr<LiveSession>> OpenSession(
      LiveSession::Options options) const;

  // Waits until the channel is connected; false after `timeout`.
  bool WaitForConnected(absl::Duration timeout) const;

  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

 private:
  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::AnimationService::Stub> stub_;
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_CLIENT_H_
