// What a served walk does besides its style: where it goes (steering.h, run
// by the foot-contact cleanup) and whether it walks or stands
// (stop_start_blend.h). One per generator with the served cleanup; it turns
// locomotion goals into the two and reports, per frame, the state and the
// moments an agent waits for (arrived, stopped, started).
#ifndef STYLEMOTION_MODELS_GENERATE_LOCOMOTION_CONTROL_H_
#define STYLEMOTION_MODELS_GENERATE_LOCOMOTION_CONTROL_H_

#include <vector>

#include "absl/status/status.h"
#include "models/motion/foot_contact.h"
#include "models/motion/steering.h"
#include "models/motion/stop_start_blend.h"

namespace stylemotion {

// One frame's locomotion, as GeneratedFrame reports it.
struct LocomotionReport {
  LocomotionState state = LocomotionState::kWalking;
  bool arrived = false;  // reached a kWalkTo goal (stood at it, with a stop)
  bool stopped = false;  // the first standing frame after a stop
  bool started = false;  // the first frame back at the walk's pace
};

class LocomotionControl {
 public:
  // `standing_poses` and `turn_degrees_per_second`: per style (StyleModel's);
  // empty when the model has none: then stops are refused, and goals turn at
  // SteeringOptions' rate.
  LocomotionControl(double fps,
                    const std::vector<std::vector<double>>& standing_poses,
                    const std::vector<double>& turn_degrees_per_second,
                    const StopStartOptions& options = {});

  // From the next frame. kStop and kStart need standing poses
  // (FAILED_PRECONDITION without); a walking goal given while the walk stands
  // or stops also starts it.
  absl::Status SetGoal(const LocomotionGoal& goal, FootContactCleanup* cleanup);

  // Before root integration: blends the frame's body-centred row toward the
  // standing pose of the style in effect (`style`, weights summing to 1), and
  // tells the cleanup how much of the walk's pace to keep and the style's
  // turn rate.
  void BlendBodyCentred(const std::vector<float>& style, double* body_centred,
                        FootContactCleanup* cleanup);

  // After the cleanup has served the frame: its report, and a stop begun for
  // a kWalkTo goal with stop_on_arrival once the point is a stop's distance
  // away.
  LocomotionReport AfterFrame(FootContactCleanup* cleanup);

  GaitPhase phase() const { return blend_.phase(); }

 private:
  const std::vector<std::vector<double>>& standing_poses_;
  const std::vector<double>& turn_rates_;
  const StopStartOptions options_;
  StopStartBlend blend_;
  std::vector<double> standing_;  // the style in effect's standing pose
  bool stop_on_arrival_ = false;  // the kWalkTo goal in effect stops there
  bool stopping_to_arrive_ = false;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_GENERATE_LOCOMOTION_CONTROL_H_
