// The real training clips of the styles a model was trained on, at the model's
// frame rate: the yardstick every evaluation criterion is measured against.
#ifndef STYLEMOTION_MODELS_EVALUATION_REAL_CLIPS_H_
#define STYLEMOTION_MODELS_EVALUATION_REAL_CLIPS_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"
#include "models/model/model.h"
#include "models/train/training_data.h"

namespace stylemotion::evaluation {

struct RealClip {
  std::string style;  // e.g. "march"
  std::string trial;  // e.g. "105_19"
  std::vector<MatrixD>
      phase_poses;  // the whole clip at the model rate, one matrix
                    // per downsampling phase; [0] is phase 0
  std::vector<FrameRange> steady;  // SteadyWalkingRanges of phase 0 (no turns)
  FrameRange walking;              // first steady frame .. last steady frame of
                                   // phase 0: the clip without its standing

  const MatrixD& poses() const { return phase_poses[0]; }
};

struct RealClips {
  mocap::Skeleton skeleton;
  double fps = 30;
  std::vector<RealClip> clips;  // one per style, in the order given

  int num_styles() const { return static_cast<int>(clips.size()); }
  // Index of the clip of `style`, or -1.
  int Find(std::string_view style) const;
  std::vector<std::string> style_names() const;
};

// Reads the skeleton (the only .asf in `data_dir`) and `<trial>.amc` of each
// clip, keeps every `drop_rate`-th frame (all phases) and finds the steady
// walking.
absl::StatusOr<RealClips> LoadRealClips(const std::string& data_dir,
                                        const std::vector<StyleClip>& clips,
                                        int drop_rate = 4);

// Two takes of one style by the same subject (CMU 105's NormalWalk trials):
// how much two takes of one style differ sets C5's tolerances.
inline constexpr char kFirstTakeTrial[] = "105_29";
inline constexpr char kSecondTakeTrial[] = "105_34";
inline constexpr char kTakeStyle[] = "normalwalk";
struct TakePair {
  RealClip first;   // kFirstTakeTrial
  RealClip second;  // kSecondTakeTrial
};
absl::StatusOr<TakePair> LoadTakePair(const std::string& data_dir,
                                      int drop_rate = 4);

// The trial of every style of `model`, from its provenance lines
// ("105_19.amc ... style=march ..."), in the model's style order.
absl::StatusOr<std::vector<StyleClip>> StyleClipsOfModel(
    const StyleModel& model);

// Ground speed of the root per frame (m/s, forward difference; the last frame
// repeats the one before).
std::vector<double> RootGroundSpeed(const MatrixD& poses, double fps);

// Centred 0.5 s moving average of the root's ground speed (m/s) per frame.
std::vector<double> SmoothSpeed(const MatrixD& poses, double fps);

// The clip's median walking speed: median of the 0.5 s moving average of the
// ground speed over frames faster than 0.2 m/s (as SteadyWalkingRanges).
double MedianWalkingSpeed(const MatrixD& poses, double fps);

// Frames of standing still: outside the walking part, with the 0.5 s moving
// average of the ground speed below 0.1 m/s.
std::vector<int> StandingFrames(const RealClip& clip, double fps);

// Start frames of the windows of `length` frames, every `hop` frames, in which
// the root typically moves at least `min_speed_fraction` x the clip's median
// walking speed: the median over the window of the 0.5 s moving average of the
// ground speed is at least that. Turn-arounds stay in (every 10 s window of
// subject 105 has one); windows that are mostly standing do not.
std::vector<int> WalkingWindows(const MatrixD& poses, double fps, int length,
                                int hop, double min_speed_fraction = 0.5);

}  // namespace stylemotion::evaluation

#endif  // STYLEMOTION_MODELS_EVALUATION_REAL_CLIPS_H_
