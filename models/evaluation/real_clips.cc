#include "models/evaluation/real_clips.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "models/mocap/amc.h"
#include "models/motion/preprocessing.h"

namespace stylemotion::evaluation {

int RealClips::Find(std::string_view style) const {
  for (int i = 0; i < num_styles(); ++i) {
    if (clips[i].style == style) return i;
  }
  return -1;
}

std::vector<std::string> RealClips::style_names() const {
  std::vector<std::string> names;
  for (const RealClip& clip : clips) names.push_back(clip.style);
  return names;
}

absl::StatusOr<RealClips> LoadRealClips(const std::string& data_dir,
                                        const std::vector<StyleClip>& clips,
                                        int drop_rate) {
  if (drop_rate < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("drop_rate = ", drop_rate, "; must be >= 1"));
  }
  if (clips.empty()) return absl::InvalidArgumentError("no style clips given");
  absl::StatusOr<std::string> asf = FindAsfFile(data_dir);
  if (!asf.ok()) return asf.status();
  absl::StatusOr<mocap::Skeleton> skeleton = mocap::ReadAsf(*asf);
  if (!skeleton.ok()) return skeleton.status();
  RealClips real;
  real.skeleton = *std::move(skeleton);
  real.fps = 120.0 / drop_rate;
  for (const StyleClip& clip : clips) {
    const std::string path = absl::StrCat(data_dir, "/", clip.trial, ".amc");
    absl::StatusOr<mocap::AmcMotion> motion =
        mocap::ReadAmc(path, real.skeleton);
    if (!motion.ok()) return motion.status();
    const MatrixD poses = mocap::AmcToPoses(real.skeleton, *motion);
    RealClip out;
    out.style = clip.style;
    out.trial = clip.trial;
    for (int phase = 0; phase < drop_rate; ++phase) {
      out.phase_poses.push_back(DropFrames(poses, drop_rate, phase));
    }
    out.steady =
        SteadyWalkingRanges(PosesToBodyCentred(out.poses()), real.fps, {});
    if (out.steady.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("clip ", clip.trial, " has no steady walking"));
    }
    out.walking = {out.steady.front().begin, out.steady.back().end};
    real.clips.push_back(std::move(out));
  }
  return real;
}

absl::StatusOr<TakePair> LoadTakePair(const std::string& data_dir,
                                      int drop_rate) {
  absl::StatusOr<RealClips> takes = LoadRealClips(
      data_dir, {{kFirstTakeTrial, kTakeStyle}, {kSecondTakeTrial, kTakeStyle}},
      drop_rate);
  if (!takes.ok()) return takes.status();
  return TakePair{std::move(takes->clips[0]), std::move(takes->clips[1])};
}

absl::StatusOr<std::vector<StyleClip>> StyleClipsOfModel(
    const StyleModel& model) {
  std::vector<StyleClip> clips;
  for (const std::string& style : model.style_names) {
    std::string trial;
    for (const std::string& line : model.provenance.data_files) {
      const std::vector<std::string> words = absl::StrSplit(line, ' ');
      for (const std::string& word : words) {
        if (word == absl::StrCat("style=", style) && !words.empty() &&
            absl::EndsWith(words[0], ".amc")) {
          trial = words[0].substr(0, words[0].size() - 4);
        }
      }
    }
    if (trial.empty()) {
      return absl::NotFoundError(absl::StrCat(
          "the model's provenance names no training clip of style '", style,
          "' (expected a data_files line \"<trial>.amc ... style=", style,
          " ...\")"));
    }
    clips.push_back({trial, style});
  }
  return clips;
}

std::vector<double> RootGroundSpeed(const MatrixD& poses, double fps) {
  const int frames = static_cast<int>(poses.rows());
  std::vector<double> speed(frames, 0.0);
  for (int t = 0; t + 1 < frames; ++t) {
    speed[t] = std::hypot(poses(t + 1, 0) - poses(t, 0),
                          poses(t + 1, 2) - poses(t, 2)) *
               fps;
  }
  if (frames >= 2) speed[frames - 1] = speed[frames - 2];
  return speed;
}

std::vector<double> SmoothSpeed(const MatrixD& poses, double fps) {
  const std::vector<double> speed = RootGroundSpeed(poses, fps);
  const int n = static_cast<int>(speed.size());
  const int half = std::max(1, static_cast<int>(std::lround(0.5 * fps))) / 2;
  std::vector<double> smooth(n);
  for (int t = 0; t < n; ++t) {
    const int lo = std::max(0, t - half), hi = std::min(n, t + half + 1);
    double sum = 0;
    for (int k = lo; k < hi; ++k) sum += speed[k];
    smooth[t] = sum / (hi - lo);
  }
  return smooth;
}

std::vector<int> StandingFrames(const RealClip& clip, double fps) {
  const std::vector<double> smooth = SmoothSpeed(clip.poses(), fps);
  std::vector<int> frames;
  for (int t = 0; t < static_cast<int>(smooth.size()); ++t) {
    const bool walking = t >= clip.walking.begin && t < clip.walking.end;
    if (!walking && smooth[t] < 0.1) frames.push_back(t);
  }
  return frames;
}

double MedianWalkingSpeed(const MatrixD& poses, double fps) {
  std::vector<double> moving;
  for (double smooth : SmoothSpeed(poses, fps)) {
    if (smooth > 0.2) moving.push_back(smooth);
  }
  if (moving.empty()) return 0;
  std::nth_element(moving.begin(), moving.begin() + moving.size() / 2,
                   moving.end());
  return moving[moving.size() / 2];
}

std::vector<int> WalkingWindows(const MatrixD& poses, double fps, int length,
                                int hop, double min_speed_fraction) {
  std::vector<int> starts;
  const int frames = static_cast<int>(poses.rows());
  if (length < 2 || hop < 1 || frames < length) return starts;
  const double median = MedianWalkingSpeed(poses, fps);
  const std::vector<double> smooth = SmoothSpeed(poses, fps);
  for (int start = 0; start + length <= frames; start += hop) {
    std::vector<double> window(smooth.begin() + start,
                               smooth.begin() + start + length);
    std::nth_element(window.begin(), window.begin() + length / 2, window.end());
    if (window[length / 2] >= min_speed_fraction * median)
      starts.push_back(start);
  }
  return starts;
}

}  // namespace stylemotion::evaluation
