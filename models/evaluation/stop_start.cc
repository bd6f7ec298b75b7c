#include "models/evaluation/stop_start.h"

#include <vector>

namespace stylemotion::evaluation {

StopStartFigures MeasureStopStart(const RealClip& clip, double fps) {
  StopStartFigures out;
  const std::vector<double> speed = SmoothSpeed(clip.poses(), fps);
  const int n = static_cast<int>(speed.size());
  const double cruise = kCruiseFraction * MedianWalkingSpeed(clip.poses(), fps);
  // Start: the last still frame before the first cruising one.
  int first_cruise = 0;
  while (first_cruise < n && speed[first_cruise] < cruise) ++first_cruise;
  int still = first_cruise;
  while (still > 0 && speed[still] >= kStillSpeed) --still;
  if (first_cruise < n && speed[still] < kStillSpeed) {
    int moving = still;
    while (moving < first_cruise && speed[moving] < kSteppingSpeed) ++moving;
    out.has_start = true;
    out.start_to_moving_seconds = (moving - still) / fps;
    out.start_to_cruise_seconds = (first_cruise - still) / fps;
  }
  // Stop: the first still frame after the last cruising one.
  int last_cruise = n - 1;
  while (last_cruise >= 0 && speed[last_cruise] < cruise) --last_cruise;
  int stopped = last_cruise;
  while (stopped >= 0 && stopped < n && speed[stopped] >= kStillSpeed)
    ++stopped;
  // Some captures end before the subject stands still: no stop then.
  if (last_cruise >= 0 && stopped < n) {
    out.has_stop = true;
    out.stop_to_still_seconds = (stopped - last_cruise) / fps;
  }
  double sum = 0;
  int count = 0;
  for (int t = 0; t < n; ++t) {
    if (speed[t] < kStillSpeed) {
      sum += speed[t];
      ++count;
    }
  }
  out.standing_root_speed = count > 0 ? sum / count : 0;
  return out;
}

}  // namespace stylemotion::evaluation
