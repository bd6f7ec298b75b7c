#include "models/evaluation/stop_start.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "models/evaluation/steering_course.h"
#include "models/generate/generator.h"

namespace stylemotion::evaluation {
namespace {

MatrixD Rows(const MatrixD& poses, int begin, int end) {
  return poses.middleRows(begin, std::max(0, end - begin));
}

// The larger of the two feet's lift: per frame and foot, its lowest point
// above that point's rest height; the largest over the frames.
double FootLift(const std::vector<std::array<Vec3, 6>>& points,
                const MeasureSettings& settings) {
  double worst = 0;
  for (const std::array<Vec3, 6>& frame : points) {
    for (int foot = 0; foot < 2; ++foot) {
      double lowest = 1e9;
      for (int k = 0; k < 3; ++k) {
        const int i = 3 * foot + k;
        lowest = std::min(lowest, frame[i].y() - settings.foot_rest_heights[i]);
      }
      worst = std::max(worst, lowest);
    }
  }
  return worst;
}

// Runs the session: walk, stop, stand, start, walk on.
absl::Status RunStopStart(Generator* generator,
                          const ServedStopStartOptions& options,
                          ServedStopStart* out) {
  const double fps = generator->model().fps;
  const int stop = static_cast<int>(std::lround(options.walk_seconds * fps));
  const int start =
      stop + static_cast<int>(std::lround(options.stand_seconds * fps));
  const int total =
      start + static_cast<int>(std::lround(options.walk_on_seconds * fps));
  out->stop_frame = stop;
  out->start_frame = start;
  out->stopped_frame = start;
  GeneratedFrame frame;
  for (int t = 0; t < total; ++t) {
    if (t == stop || t == start) {
      LocomotionGoal goal;
      goal.kind = t == stop ? LocomotionGoal::Kind::kStop
                            : LocomotionGoal::Kind::kStart;
      if (absl::Status s = generator->SetGoal(goal); !s.ok()) return s;
    }
    generator->Step(&frame);
    if (t == 0) out->poses.resize(total, frame.pose.size());
    for (size_t c = 0; c < frame.pose.size(); ++c)
      out->poses(t, c) = frame.pose[c];
    if (frame.stopped && !out->stopped_event) {
      out->stopped_event = true;
      out->stopped_frame = t;
    }
    out->started_event |= frame.started;
  }
  return absl::OkStatus();
}

}  // namespace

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

std::vector<double> RealStandingJerk(const RealClips& real,
                                     const MeasureSettings& settings) {
  std::vector<double> jerks;
  const int min_run = static_cast<int>(std::lround(real.fps));
  for (const RealClip& clip : real.clips) {
    const std::vector<int> frames = StandingFrames(clip, real.fps);
    for (size_t i = 0; i < frames.size();) {
      size_t j = i + 1;
      while (j < frames.size() && frames[j] == frames[j - 1] + 1) ++j;
      if (static_cast<int>(j - i) >= min_run) {
        jerks.push_back(MeanSquaredJointJerk(
            real.skeleton, Rows(clip.poses(), frames[i], frames[j - 1] + 1),
            real.fps, settings.jerk_bones));
      }
      i = j;
    }
  }
  return jerks;
}

absl::StatusOr<ServedStopStart> StopAndStart(
    std::shared_ptr<const StyleModel> model, const std::string& style,
    const MeasureSettings& settings, const ServedStopStartOptions& options) {
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      ServedGenerator(model, style, options.rng_seed, options.gibbs_iterations);
  if (!generator.ok()) return generator.status();
  ServedStopStart out;
  out.style = style;
  if (absl::Status s = RunStopStart(generator->get(), options, &out); !s.ok()) {
    return s;
  }
  const double fps = model->fps;
  const std::vector<double> speed = SmoothSpeed(out.poses, fps);
  out.walking_speed =
      MedianWalkingSpeed(Rows(out.poses, 0, out.stop_frame), fps);
  // Stop: the first frame from which the walk stays still until the start,
  // whose steps the smoothed speed shows half its window early.
  const int half_window = static_cast<int>(std::lround(0.5 * fps)) / 2;
  const int last_still = out.start_frame - half_window;
  int still = last_still;
  while (still > out.stop_frame && speed[still - 1] < kStoppedSpeed) --still;
  out.stop_to_still_seconds = (still - out.stop_frame) / fps;
  const MatrixD standing = Rows(out.poses, out.stopped_frame, out.start_frame);
  for (int t = out.stopped_frame + half_window; t < last_still; ++t) {
    out.standing_root_speed = std::max(out.standing_root_speed, speed[t]);
  }
  const std::vector<std::array<Vec3, 6>> feet =
      FootPoints(model->skeleton, standing);
  out.standing_skating = FootSkating(feet, fps, settings.foot_rest_heights);
  out.standing_foot_lift = FootLift(feet, settings);
  out.standing_jerk =
      MeanSquaredJointJerk(model->skeleton, standing, fps, settings.jerk_bones);
  // Start: as the real clips' figures, from the start command.
  const int n = static_cast<int>(speed.size());
  int moving = out.start_frame, cruise = out.start_frame;
  while (moving < n && speed[moving] < kSteppingSpeed) ++moving;
  while (cruise < n && speed[cruise] < kCruiseFraction * out.walking_speed) {
    ++cruise;
  }
  out.start_to_moving_seconds = (moving - out.start_frame) / fps;
  out.start_to_cruise_seconds = (cruise - out.start_frame) / fps;
  return out;
}

}  // namespace stylemotion::evaluation
