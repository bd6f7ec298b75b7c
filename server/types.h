// Domain types of the animation server: what a session is configured with and
// what clients can ask of it, free of protobuf and gRPC. requests.h (from
// stylemotion.v1 messages) and conversions.h (to them) are the only code that
// maps them.
#ifndef STYLEMOTION_SERVER_TYPES_H_
#define STYLEMOTION_SERVER_TYPES_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/time/time.h"
#include "models/generate/generator.h"
#include "models/model/model.h"
#include "models/model/style_spec.h"

namespace stylemotion::server {

enum class Pacing {
  kRealTime,  // frame i is due at start + i / fps (pauses shift the schedule)
  kAsFastAsRead,  // a frame whenever the outbox has room
};
const char* PacingToString(Pacing pacing);  // "real_time", "fast"

enum class CoordinateSystem {
  kNative,  // right-handed, Y up, metres (the mocap's own frame)
  kUnity,   // left-handed, Y up, Z forward, metres
  kUnreal,  // left-handed, Z up, X forward, centimetres
};
const char* CoordinateSystemToString(CoordinateSystem coordinates);

// What each frame carries besides the root and the joint rotations.
struct FrameOptions {
  CoordinateSystem coordinates = CoordinateSystem::kNative;
  bool include_exp_map = false;
  bool include_world_positions = false;
  bool report_locomotion = false;  // Frame.locomotion (served sessions)
  bool humanoid_rig = false;  // RIG_HUMANOID: pose StyleModel::humanoid_rig
};

// A validated LocomotionGoal (native frame) and when it applies: 0, or a
// frame already generated, is the next frame generated.
// What a session's goals may ask of it.
struct GoalAbility {
  bool steer = false;  // the served cleanup runs
  bool stop = false;   // and the model has standing poses
  static GoalAbility Of(const StyleModel& model, bool foot_contact_cleanup) {
    return {foot_contact_cleanup,
            foot_contact_cleanup && !model.standing_poses.empty()};
  }
};

struct GoalChange {
  LocomotionGoal goal;
  uint64_t at_frame = 0;
};

// A validated OpenSession.
struct SessionConfig {
  std::string model_id;
  std::shared_ptr<const StyleModel> model;
  GeneratorOptions generator;   // mode, style, seed, Gibbs iterations, RNG seed
  bool rng_seed_given = false;  // false: the scheduler picks generator.rng_seed
  Pacing pacing = Pacing::kRealTime;
  uint64_t frame_limit = 0;  // 0: the server's maximum
  FrameOptions frame;
  std::optional<LocomotionGoal> goal;  // open.goal
  // Crowds: a character of another session's stream (AddCharacter); its
  // frames, events and start carry this id, and its end does not end the
  // stream. Empty: the stream's own session.
  std::string character_id;
  // Who asked (audit lines): the bearer token's tenant ("" without tokens)
  // and gRPC's peer string.
  std::string tenant;
  std::string peer;
  // Crowds: called once by the scheduler when the character is refused or its
  // session ends, so its stream forgets it (its id and its slot free again).
  std::function<void()> on_character_end;
};

// A validated StyleUpdate: a dense weight vector over the model's styles,
// sum 1.
struct StyleChange {
  StyleTarget target;  // weights and transition, checked
  // When a streaming session's reactor read it (for
  // StreamLatencies::style_update_delay); unset for bakes.
  std::optional<absl::Time> received;
  // Streaming: the frame index it applies from; 0: the next frame generated.
  uint64_t at_frame = 0;
};
enum class ControlAction { kPause, kResume, kClose };

// A validated BakeRequest.
struct BakeKey {
  int64_t frame =
      0;  // first frame the key applies to: ceil(time_seconds * fps)
  StyleChange change;
};
struct BakeGoalKey {
  int64_t frame = 0;  // first frame the goal applies to
  LocomotionGoal goal;
};
struct BakeSpec {
  std::string model_id;
  std::shared_ptr<const StyleModel> model;
  GeneratorOptions generator;  // style = the first key's weights
  bool rng_seed_given = false;
  std::vector<BakeKey> keys;  // keys[0].frame == 0, frames strictly increasing
  std::vector<BakeGoalKey> goals;  // frames non-decreasing
  int64_t frames = 0;
  FrameOptions frame;
};

// An in-stream notice to the client (SessionEvent).
// Sessions and frames of one tenant and model (the /metrics labels).
struct TenantModelCounts {
  int64_t active = 0;    // sessions holding a slot
  int64_t admitted = 0;  // sessions given a slot, ever
  int64_t frames = 0;    // frames generated
};
// By (tenant, model id); the tenant is "" without bearer tokens.
using TenantModelStats =
    std::map<std::pair<std::string, std::string>, TenantModelCounts>;

struct SessionNotice {
  enum class Kind {
    kBackpressure,
    kStyleUpdated,
    kPaused,
    kResumed,
    kGoalAccepted,
    kGoalArrived,
    kGoalRejected,
    kStopped,
    kStarted,
    kCharacterRejected,
    kCharacterEnded,
    kDraining
  };
  Kind kind = Kind::kStyleUpdated;
  std::string message;
  uint64_t frame_index = 0;       // the next frame's index
  uint64_t frames_held_back = 0;  // running total for the session
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_TYPES_H_
