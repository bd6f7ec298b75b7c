// How real walks start and stop: the figures a served stop and start will be
// held to (issue 24), measured first on subject 105's clips, which begin and
// end with about 2 s of standing. Speeds are the 0.5 s moving average of the
// root's ground speed (real_clips.h SmoothSpeed).
#ifndef STYLEMOTION_MODELS_EVALUATION_STOP_START_H_
#define STYLEMOTION_MODELS_EVALUATION_STOP_START_H_

#include "models/evaluation/real_clips.h"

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

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_STOP_START_H_
