// Builds model training data from CMU clips: reads ASF/AMC, drops 120 -> 30
// fps, converts to body-centred channels, keeps the steady walking and
// normalises.
//
// How standing and turning are treated: every subject 105 clip starts (and
// ends) with about 2 s of standing and turns around at each end of the room.
// Neither is walking in a style, and turns teach a model to walk in circles, so
// both are cut out: a frame is kept when the root's ground speed, smoothed over
// 0.5 s, is at least `min_speed_fraction` of the clip's median walking speed
// and the heading change, averaged over 1 s (one gait cycle, which cancels the
// hips' own sway), is below `max_turn_degrees_per_second`. Each maximal run of
// kept frames of at least `min_segment_seconds` becomes a separate training
// sequence, so no window spans a turn. All `drop_rate` phases of the 120 fps
// clip are used as separate 30 fps sequences (4x the cases, same motion).
#ifndef STYLEMOTION_MODELS_TRAIN_TRAINING_DATA_H_
#define STYLEMOTION_MODELS_TRAIN_TRAINING_DATA_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "models/model/model.h"
#include "models/motion/preprocessing.h"
#include "models/train/training.h"

namespace stylemotion {

struct StyleClip {
  std::string trial;  // file stem, e.g. "105_19"
  std::string style;  // style name, e.g. "march"
};

// The one .asf file of a CMU subject folder.
absl::StatusOr<std::string> FindAsfFile(const std::string& data_dir);

// "105_19=march,105_17=quickwalk" -> clips.
absl::StatusOr<std::vector<StyleClip>> ParseStyleClips(const std::string& spec);

// A clip whose fastest 3 s turn slower than this has no turn-around to
// measure its style's turning pace on.
inline constexpr double kMinTurnDegreesPerSecond = 30;

struct TrainingDataOptions {
  int source_fps = 120;
  int drop_rate = 4;  // 120 -> 30 fps
  bool all_phases = true;
  double min_speed_fraction = 0.5;
  double max_turn_degrees_per_second = 30;
  double min_segment_seconds = 1.5;
  // Weight of the root's velocity channels (heading change, forward and
  // lateral speed) against the other features: their normalised values are
  // scaled by it, so their errors count weight^2 times as much in training.
  double root_velocity_weight = 1;
};

// Steady-walking frame runs [begin, end) of one body-centred clip at `fps`.
struct FrameRange {
  int begin = 0;
  int end = 0;
};
// The 0.5 s centred mean of the root's ground speed (m/s) per frame.
std::vector<double> SmoothGroundSpeed(const MatrixD& body_centred, double fps);

// The mean body-centred row over the frames before the walk and after it whose
// smoothed speed is under 0.1 m/s (velocity channels 0); empty if none.
std::vector<double> StandingPose(const MatrixD& body_centred, double fps);

std::vector<FrameRange> SteadyWalkingRanges(const MatrixD& body_centred,
                                            double fps,
                                            const TrainingDataOptions& options);

struct TrainingData {
  mocap::Skeleton skeleton;
  FeatureSpec features;
  std::vector<std::string> style_names;  // in the order the clips named them
  SequenceSet sequences;  // normalised features, one label per sequence
  std::vector<SeedClip>
      seed_clips;  // per style: its longest steady run (phase 0)
  // Per style: the mean body-centred row of its clip's standing (before and
  // after the walk), velocities 0, and its fastest turn over 3 s (deg/s,
  // FastestTurnDegreesPerSecond: the turn-arounds); a clip that never stands
  // or turns (under kMinTurnDegreesPerSecond) gets the others' mean. Empty
  // when no clip stands.
  std::vector<std::vector<double>> standing_poses;
  std::vector<double> turn_degrees_per_second;
  std::vector<std::string> data_files;  // provenance lines
  double fps = 30;
  std::string treatment;  // the comment above, with the numbers used
};

// Reads `<data_dir>/105.asf`-style skeleton (the only .asf in the folder) and
// each clip's `<trial>.amc`.
absl::StatusOr<TrainingData> LoadTrainingData(
    const std::string& data_dir, const std::vector<StyleClip>& clips,
    const TrainingDataOptions& options = {});

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_TRAIN_TRAINING_DATA_H_
