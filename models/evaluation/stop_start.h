// How real walks start and stop: the figures a served stop and start will be
// held to (issue 24), measured first on subject 105's clips, which begin and
// end with about 2 s of standing. Speeds are the 0.5 s moving average of the
// root's ground speed (real_clips.h SmoothSpeed).
#ifndef STYLEMOTION_MODELS_EVALUATION_STOP_START_H_
#define STYLEMOTION_MODELS_EVALUATION_STOP_START_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/evaluation/motion_measures.h"
#include "models/evaluation/real_clips.h"
#include "models/model/model.h"

namespace stylemotion::evaluation {

inline constexpr double kStillSpeed = 0.1;  // m/s: standing (as StandingFrames)
inline constexpr double kSteppingSpeed = 0.2;   // m/s: a step has been taken
inline constexpr double kCruiseFraction = 0.9;  // of the median walking speed

struct StopStartFigures {
  // Start: from the last still frame before the walk to the first moving
  // frame, and to the first frame at 0.9 of the walk's median speed.
  double start_to_moving_seconds = 0;
  double start_to_cruise_seconds = 0;
  // Stop: from the last frame at 0.9 of the median speed to the first still
  // frame after it.
  double stop_to_still_seconds = 0;
  // Standing: mean smoothed root speed over the still frames (m/s).
  double standing_root_speed = 0;
  bool has_start = false, has_stop = false;
};

StopStartFigures MeasureStopStart(const RealClip& clip, double fps);

// Mean squared joint jerk (MeanSquaredJointJerk) of each run of at least 1 s
// of the clips' standing frames (StandingFrames): how still real people stand.
std::vector<double> RealStandingJerk(const RealClips& real,
                                     const MeasureSettings& settings);

// A served session told to stop, stand and start again (issue 24's targets).
inline constexpr double kStoppedSpeed = 0.05;  // m/s: a served stop is over

struct ServedStopStartOptions {
  double walk_seconds = 6;   // before the stop command
  double stand_seconds = 4;  // from the stop command to the start command
  double walk_on_seconds = 4;
  uint64_t rng_seed = 7;
  int gibbs_iterations = 0;  // 0: the model's default
};

struct ServedStopStart {
  std::string style;
  // From the stop command to the first frame whose smoothed root speed
  // stays under kStoppedSpeed until the start command.
  double stop_to_still_seconds = 0;
  // Over the standing frames (the stopped event to the start command): the
  // largest smoothed root speed (half the smoothing window in from either
  // end, so neither the stop nor the start shows), the foot points' skating
  // (FootSkating), the
  // larger of the two feet's lift (the lowest point of each foot above its
  // rest height, at worst), and the joints' mean squared jerk.
  double standing_root_speed = 0;
  double standing_skating = 0;
  double standing_foot_lift = 0;
  double standing_jerk = 0;
  // From the start command, as the real figures (StopStartFigures) read them.
  double start_to_moving_seconds = 0;
  double start_to_cruise_seconds = 0;
  double walking_speed = 0;  // median smoothed speed before the stop
  bool stopped_event = false, started_event = false;
  int stop_frame = 0, stopped_frame = 0, start_frame = 0;
  MatrixD poses;  // the served pose rows of the whole run
};

absl::StatusOr<ServedStopStart> StopAndStart(
    std::shared_ptr<const StyleModel> model, const std::string& style,
    const MeasureSettings& settings,
    const ServedStopStartOptions& options = {});

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_STOP_START_H_
