// Stopping and starting a served walk (docs/design/stop_start.md). A stop
// blends the generated walk, in body-centred channels (preprocessing.h), into
// the style's standing pose, which the trainer measures on the real clips'
// standing: the root's velocities shrink to zero and the joints move to the
// standing pose over `stop_seconds`, along a smoothstep, so the walk slows
// over about two steps and ends still with both feet down (the cleanup keeps
// planted feet where they are). A start runs the same blend back over
// `start_seconds` into the walk the model is generating. The model keeps
// walking underneath, so a start steps off in the session's style at once.
//
// Fixed-size state; no allocation per frame.
#ifndef STYLEMOTION_MODELS_MOTION_STOP_START_BLEND_H_
#define STYLEMOTION_MODELS_MOTION_STOP_START_BLEND_H_

#include "absl/status/status.h"

namespace stylemotion {

enum class GaitPhase { kWalking, kStopping, kStanding, kStarting };

struct StopStartOptions {
  // The real clips go from their walking pace to standing in 1.3-2.2 s and
  // from standing to their pace in 0.6-1.8 s
  // (models_evaluation_stop_start_test).
  double stop_seconds = 1.2;
  double start_seconds = 0.7;
};

absl::Status Validate(const StopStartOptions& options);

class StopStartBlend {
 public:
  StopStartBlend(double fps, const StopStartOptions& options = {});

  // From the next frame: slow down into standing, or step off into the walk.
  // Either may come at any phase; a reversal continues from the blend in
  // effect, so nothing pops. Stop while standing and Start while walking do
  // nothing.
  void Stop();
  void Start();

  // Advances one frame and blends the body-centred row (`size` channels) in
  // place toward `standing` (the same layout): channels 2-4 (heading change,
  // forward and lateral speed) are scaled by 1 - w, the others mixed with
  // weight w, where w is the standing weight after this frame's step.
  void Apply(const double* standing, int size, double* body_centred);

  GaitPhase phase() const { return phase_; }
  // 0 while walking, 1 while standing.
  double standing_weight() const;
  // True on the one frame that completed a stop (the first standing frame) or
  // a start (the first frame back at the walk's pace).
  bool stopped() const { return stopped_; }
  bool started() const { return started_; }
  // Distance (in units of the walk's speed times seconds) a stop begun now
  // covers: the integral of 1 - w over the stop, from this frame.
  double StopDistanceSeconds() const;

  // Forgets the transition: walking.
  void Reset();

 private:
  const double stop_step_;   // progress per frame while stopping
  const double start_step_;  // progress per frame while starting
  const double fps_;
  GaitPhase phase_ = GaitPhase::kWalking;
  double progress_ = 0;  // 0 walking .. 1 standing; w = smoothstep(progress)
  bool stopped_ = false, started_ = false;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MOTION_STOP_START_BLEND_H_
