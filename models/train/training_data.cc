#include "models/train/training_data.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "models/mocap/amc.h"
#include "models/mocap/skeleton.h"
#include "models/motion/steering.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;
// m/s, of the 0.5 s mean ground speed: anything slower is not walking, and
// below kStandingSpeed the clip stands (as evaluation/stop_start.h reads it).
constexpr double kMovingSpeed = 0.2;
constexpr double kStandingSpeed = 0.1;

// Centred moving average over `window` frames (shrinking at the ends).
std::vector<double> MovingAverage(const std::vector<double>& x, int window) {
  const int n = static_cast<int>(x.size());
  std::vector<double> prefix(n + 1, 0.0);
  for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + x[i];
  std::vector<double> out(n);
  const int half = window / 2;
  for (int i = 0; i < n; ++i) {
    const int lo = std::max(0, i - half), hi = std::min(n, i + half + 1);
    out[i] = (prefix[hi] - prefix[lo]) / (hi - lo);
  }
  return out;
}

// A cheap content digest for provenance (FNV-1a, 64 bit).
absl::StatusOr<std::string> FileDigest(const std::string& path,
                                       uint64_t* size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  uint64_t hash = 1469598103934665603ULL;
  *size = 0;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof(buffer)) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      hash = (hash ^ static_cast<unsigned char>(buffer[i])) * 1099511628211ULL;
    }
    *size += in.gcount();
  }
  return absl::StrFormat("%016x", hash);
}

// Every style needs a standing pose for its stops and a turn rate: one whose
// clip never stands (or turns) takes the mean of the others'. When no clip
// stands, the model gets neither and serves no stops.
void FillMissingLocomotion(TrainingData* data) {
  std::vector<double> mean;
  int count = 0;
  for (const std::vector<double>& pose : data->standing_poses) {
    if (pose.empty()) continue;
    if (mean.empty()) mean.assign(pose.size(), 0.0);
    for (size_t c = 0; c < pose.size(); ++c) mean[c] += pose[c];
    ++count;
  }
  if (count == 0) {
    data->standing_poses.clear();
    data->turn_degrees_per_second.clear();
    return;
  }
  for (double& value : mean) value /= count;
  for (std::vector<double>& pose : data->standing_poses) {
    if (pose.empty()) pose = mean;
  }
  double rate_sum = 0;
  int rates = 0;
  for (double rate : data->turn_degrees_per_second) {
    if (rate < kMinTurnDegreesPerSecond) continue;
    rate_sum += rate;
    ++rates;
  }
  for (double& rate : data->turn_degrees_per_second) {
    // 60 deg/s, the steering's default, when no clip turns at all.
    if (rate < kMinTurnDegreesPerSecond)
      rate = rates > 0 ? rate_sum / rates : 60;
  }
}

}  // namespace

absl::StatusOr<std::string> FindAsfFile(const std::string& data_dir) {
  std::error_code error;
  if (!std::filesystem::exists(data_dir, error)) {
    return absl::NotFoundError(
        absl::StrCat("data folder '", data_dir, "' does not exist"));
  }
  if (!std::filesystem::is_directory(data_dir, error)) {
    return absl::InvalidArgumentError(
        absl::StrCat("data folder '", data_dir, "' is not a folder"));
  }
  std::vector<std::string> found;
  for (const auto& entry :
       std::filesystem::directory_iterator(data_dir, error)) {
    if (entry.path().extension() == ".asf")
      found.push_back(entry.path().string());
  }
  if (found.size() != 1) {
    return absl::InvalidArgumentError(absl::StrCat("data folder '", data_dir,
                                                   "' has ", found.size(),
                                                   " .asf files; expected 1"));
  }
  return found[0];
}

absl::StatusOr<std::vector<StyleClip>> ParseStyleClips(
    const std::string& spec) {
  std::vector<StyleClip> clips;
  for (absl::string_view item :
       absl::StrSplit(spec, ',', absl::SkipWhitespace())) {
    std::vector<std::string> parts =
        absl::StrSplit(absl::StripAsciiWhitespace(item), '=');
    // Names are looked up stripped (style_spec.h): store them so.
    for (std::string& part : parts) {
      part = std::string(absl::StripAsciiWhitespace(part));
    }
    if (parts.size() != 2 || parts[0].empty() || parts[1].empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "style clip '", item, "' is not of the form trial=style"));
    }
    for (const StyleClip& c : clips) {
      if (c.style == parts[1]) {
        return absl::InvalidArgumentError(
            absl::StrCat("style '", parts[1], "' is named twice"));
      }
    }
    clips.push_back({parts[0], parts[1]});
  }
  if (clips.empty()) return absl::InvalidArgumentError("no style clips given");
  return clips;
}

std::vector<double> SmoothGroundSpeed(const MatrixD& body_centred, double fps) {
  const int frames = static_cast<int>(body_centred.rows());
  std::vector<double> speed(frames);
  for (int t = 0; t < frames; ++t) {
    speed[t] = std::hypot(body_centred(t, 3), body_centred(t, 4)) * fps;
  }
  return MovingAverage(speed,
                       std::max(1, static_cast<int>(std::lround(0.5 * fps))));
}

std::vector<double> StandingPose(const MatrixD& body_centred, double fps) {
  const std::vector<double> speed = SmoothGroundSpeed(body_centred, fps);
  const int frames = static_cast<int>(speed.size());
  int first_moving = frames, last_moving = -1;
  for (int t = 0; t < frames; ++t) {
    if (speed[t] > kMovingSpeed) {
      first_moving = std::min(first_moving, t);
      last_moving = t;
    }
  }
  std::vector<double> pose(body_centred.cols(), 0.0);
  int count = 0;
  for (int t = 0; t < frames; ++t) {
    if (speed[t] >= kStandingSpeed || (t > first_moving && t < last_moving)) {
      continue;
    }
    for (int c = 0; c < body_centred.cols(); ++c) pose[c] += body_centred(t, c);
    ++count;
  }
  if (count == 0) return {};
  for (double& value : pose) value /= count;
  pose[2] = pose[3] = pose[4] = 0;  // heading change, forward, lateral speed
  return pose;
}

std::vector<FrameRange> SteadyWalkingRanges(
    const MatrixD& body_centred, double fps,
    const TrainingDataOptions& options) {
  const int frames = static_cast<int>(body_centred.rows());
  std::vector<double> turn(frames);
  for (int t = 0; t < frames; ++t) {
    turn[t] = body_centred(t, 2) * fps * 180.0 / kPi;
  }
  const std::vector<double> smooth_speed = SmoothGroundSpeed(body_centred, fps);
  std::vector<double> turn_rate = MovingAverage(
      turn, std::max(1, static_cast<int>(std::lround(1.0 * fps))));
  std::vector<double> moving;
  for (double s : smooth_speed) {
    if (s > kMovingSpeed) moving.push_back(s);
  }
  if (moving.empty()) return {};
  std::nth_element(moving.begin(), moving.begin() + moving.size() / 2,
                   moving.end());
  const double median = moving[moving.size() / 2];
  const int min_length =
      static_cast<int>(std::ceil(options.min_segment_seconds * fps));
  std::vector<FrameRange> ranges;
  int begin = -1;
  for (int t = 0; t <= frames; ++t) {
    const bool steady =
        t < frames && smooth_speed[t] >= options.min_speed_fraction * median &&
        std::abs(turn_rate[t]) < options.max_turn_degrees_per_second;
    if (steady && begin < 0) begin = t;
    if (!steady && begin >= 0) {
      if (t - begin >= min_length) ranges.push_back({begin, t});
      begin = -1;
    }
  }
  return ranges;
}

absl::StatusOr<TrainingData> LoadTrainingData(
    const std::string& data_dir, const std::vector<StyleClip>& clips,
    const TrainingDataOptions& options) {
  if (options.source_fps < 1 || options.source_fps > 1000 ||
      options.drop_rate < 1 || options.drop_rate > options.source_fps) {
    return absl::InvalidArgumentError(absl::StrCat(
        "drop_rate = ", options.drop_rate, " and source_fps = ",
        options.source_fps, "; need 1 <= drop_rate <= source_fps <= 1000"));
  }
  if (!(options.root_velocity_weight > 0 &&
        options.root_velocity_weight <= 100)) {
    return absl::InvalidArgumentError(absl::StrCat("root_velocity_weight ",
                                                   options.root_velocity_weight,
                                                   " is not in (0, 100]"));
  }
  absl::StatusOr<std::string> asf_path = FindAsfFile(data_dir);
  if (!asf_path.ok()) return asf_path.status();
  absl::StatusOr<mocap::Skeleton> skeleton = mocap::ReadAsf(*asf_path);
  if (!skeleton.ok()) return skeleton.status();

  TrainingData data;
  data.skeleton = *std::move(skeleton);
  data.fps = static_cast<double>(options.source_fps) / options.drop_rate;
  const int phases = options.all_phases ? options.drop_rate : 1;

  // Body-centred steady runs per clip and phase, before normalisation.
  std::vector<MatrixD> runs;
  std::vector<int> run_labels;
  std::vector<int> seed_run(clips.size(), -1);
  for (size_t c = 0; c < clips.size(); ++c) {
    const std::string path =
        absl::StrCat(data_dir, "/", clips[c].trial, ".amc");
    absl::StatusOr<mocap::AmcMotion> motion =
        mocap::ReadAmc(path, data.skeleton);
    if (!motion.ok()) return motion.status();
    const MatrixD poses = mocap::AmcToPoses(data.skeleton, *motion);
    uint64_t size = 0;
    absl::StatusOr<std::string> digest = FileDigest(path, &size);
    if (!digest.ok()) return digest.status();
    data.style_names.push_back(clips[c].style);
    const MatrixD phase0 = DropFrames(poses, options.drop_rate);
    data.standing_poses.push_back(
        StandingPose(PosesToBodyCentred(phase0), data.fps));
    data.turn_degrees_per_second.push_back(
        FastestTurnDegreesPerSecond(phase0, data.fps));
    int kept_frames = 0;
    for (int phase = 0; phase < phases; ++phase) {
      const MatrixD body =
          PosesToBodyCentred(DropFrames(poses, options.drop_rate, phase));
      for (const FrameRange& range :
           SteadyWalkingRanges(body, data.fps, options)) {
        runs.push_back(body.middleRows(range.begin, range.end - range.begin));
        run_labels.push_back(static_cast<int>(c));
        if (phase == 0) {
          kept_frames += range.end - range.begin;
          if (seed_run[c] < 0 ||
              runs.back().rows() > runs[seed_run[c]].rows()) {
            seed_run[c] = static_cast<int>(runs.size()) - 1;
          }
        }
      }
    }
    if (seed_run[c] < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "clip ", clips[c].trial, " has no steady walking of at least ",
          options.min_segment_seconds, " s"));
    }
    data.data_files.push_back(
        absl::StrFormat("%s.amc bytes=%d fnv1a64=%s style=%s frames=%d "
                        "steady_frames_at_%gfps=%d",
                        clips[c].trial, size, *digest, clips[c].style,
                        motion->values.rows(), data.fps, kept_frames));
  }

  absl::StatusOr<FeatureSpec> spec = FitFeatureSpec(runs);
  if (!spec.ok()) return spec.status();
  data.features = *std::move(spec);
  // Body-centred channels 2-4 are heading change, forward and lateral speed.
  for (int k = 0; k < data.features.num_features(); ++k) {
    const int channel = data.features.kept_channels[k];
    if (channel >= 2 && channel <= 4) {
      data.features.stddev[k] /=
          static_cast<Scalar>(options.root_velocity_weight);
    }
  }
  data.sequences.num_labels = static_cast<int>(clips.size());
  for (size_t r = 0; r < runs.size(); ++r) {
    data.sequences.sequences.push_back(
        NormalizeFeatures(data.features, runs[r]));
    data.sequences.labels.push_back(run_labels[r]);
  }
  for (size_t c = 0; c < clips.size(); ++c) {
    data.seed_clips.push_back({clips[c].style, static_cast<int>(c),
                               data.sequences.sequences[seed_run[c]]});
  }
  FillMissingLocomotion(&data);
  data.treatment = absl::StrFormat(
      "Standing and turn-arounds are cut out: frames are kept where the 0.5 s "
      "mean ground "
      "speed is >= %.2f x the clip's median walking speed and the 1 s mean "
      "heading change "
      "is < %.0f deg/s; each run of >= %.1f s is its own sequence, so no "
      "training window "
      "spans a turn. %d downsampling phase(s) of %d fps -> %.0f fps are used. "
      "Each style's standing pose is the mean of its clip's frames before "
      "the walk and after it with a 0.5 s mean ground speed < 0.1 m/s; its "
      "turn rate is its clip's fastest 3 s of turning.",
      options.min_speed_fraction, options.max_turn_degrees_per_second,
      options.min_segment_seconds, phases, options.source_fps, data.fps);
  return data;
}

}  // namespace stylemotion
