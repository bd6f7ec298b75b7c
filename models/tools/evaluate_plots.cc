#include "models/tools/evaluate_plots.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "models/evaluation/style_cues.h"
#include "models/motion/foot_contact.h"
#include "models/render/plot.h"

namespace stylemotion::evaluation {

// --position_plot: C4's position t of every pair's seed-1 blend, pairs sorted
// by the real linear blend's, with the band that passes. (Served positions
// are the raw ones wherever the same windows move: the cleanup moves only the
// root, the style space reads root-relative joints.)
absl::Status WritePositionPlot(const ExperimentResult& result,
                               const std::string& path) {
  struct Pair {
    double real = 0, model = 0, lo = 0, hi = 0;
  };
  std::map<std::pair<int, int>, Pair> pairs;
  for (const ExperimentRun& run : result.runs) {
    if (run.one_hot() || run.seed != 1) continue;
    Pair& p = pairs[{run.a, run.b}];
    const double t = run.verdict.position.t;
    if (run.approach == Approach::kAnimationBlend) {
      p.real = t;
      for (const Check& c : run.verdict.checks) {
        if (c.name == "C4.position") p.lo = c.lo, p.hi = c.hi;
      }
    } else if (run.approach == Approach::kHfcrbmMultiPath) {
      p.model = t;
    }
  }
  std::vector<Pair> sorted;
  for (const auto& [key, p] : pairs) sorted.push_back(p);
  std::sort(sorted.begin(), sorted.end(),
            [](const Pair& x, const Pair& y) { return x.real < y.real; });
  std::vector<render::Series> series = {{"real linear blend", {}},
                                        {"HFCRBM multi-path", {}},
                                        {"band, low", {}},
                                        {"band, high", {}}};
  for (const Pair& p : sorted) {
    for (auto [k, v] : {std::pair{0, p.real}, std::pair{1, p.model},
                        std::pair{2, p.lo}, std::pair{3, p.hi}}) {
      series[k].values.push_back(v);
    }
  }
  render::LinePlotOptions options;
  options.title = "50/50 blends on their a-b style axis (0 = a, 1 = b), seed 1";
  options.x_label = "pair, sorted by the real blend's position";
  options.y_label = "position t";
  options.y_min = -0.25;
  options.y_max = 1.75;
  options.width = 720;
  options.height = 320;
  return render::WriteLinePlot(path, series, options);
}

// "a:b", two different styles of `clips`, as indices; `flag` names the flag
// in the error.
absl::StatusOr<std::pair<int, int>> ParseStylePair(const RealClips& clips,
                                                   const std::string& flag,
                                                   const std::string& pair) {
  const std::vector<std::string> names = absl::StrSplit(pair, ':');
  const int a = names.size() == 2 ? clips.Find(names[0]) : -1;
  const int b = names.size() == 2 ? clips.Find(names[1]) : -1;
  if (a < 0 || b < 0 || a == b) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--", flag, ": '", pair, "' is not two different known styles a:b"));
  }
  return std::make_pair(a, b);
}

// --weight_plot: net speed and ankle lift of one pair against the weight of
// b, for the real linear blend and HFCRBM multi-path (raw and served).
absl::StatusOr<std::vector<std::string>> WriteWeightPlots(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    const ExperimentOptions& experiment, int a, int b,
    const std::string& prefix) {
  const RealClips& clips = judge.clips();
  const std::string names[2] = {clips.clips[a].style, clips.clips[b].style};
  auto calibration = CalibrateFootContact(*hfcrbm, experiment.served_cleanup);
  if (!calibration.ok()) return calibration.status();
  const int frames =
      static_cast<int>(std::lround(experiment.seconds * clips.fps));
  std::vector<render::Series> speed = {{"real linear blend", {}},
                                       {"HFCRBM multi-path, served", {}},
                                       {"HFCRBM multi-path, raw", {}}};
  std::vector<render::Series> lift = speed;
  for (int k = 0; k <= 10; ++k) {
    const double weight_b = 0.1 * k;
    std::vector<MatrixD> clips_at(3);
    for (Approach approach :
         {Approach::kAnimationBlend, Approach::kHfcrbmMultiPath}) {
      auto poses = BlendClip(approach, clips, fcrbm, hfcrbm, a, b, 1 - weight_b,
                             /*seed=*/1, frames, experiment.generation);
      if (!poses.ok()) return poses.status();
      if (approach == Approach::kAnimationBlend) {
        clips_at[0] = *std::move(poses);
      } else {
        clips_at[1] = CleanFootContact(hfcrbm->skeleton, *calibration, *poses,
                                       experiment.served_cleanup);
        clips_at[2] = *std::move(poses);
      }
    }
    for (int s = 0; s < 3; ++s) {
      const ClipMeasurement m = judge.Measure(clips_at[s]);
      speed[s].values.push_back(m.motion.net_speed.speed);
      lift[s].values.push_back(m.cues[kAnkleLift]);
    }
  }
  std::vector<std::string> written;
  for (const auto& [series, what, unit] :
       {std::make_tuple(&speed, "net_speed", "net speed (m/s)"),
        std::make_tuple(&lift, "ankle_lift", "ankle lift (m)")}) {
    render::LinePlotOptions options;
    options.title = absl::StrFormat("%s x %s: %s against the weight of %s",
                                    names[0], names[1], unit, names[1]);
    options.x_label = absl::StrCat("weight of ", names[1]);
    options.x_start = 0;
    options.x_step = 0.1;
    options.y_label = unit;
    options.y_min = 0;
    options.width = 560;
    options.height = 300;
    const std::string path = absl::StrCat(prefix, "_", what, ".png");
    if (absl::Status s = render::WriteLinePlot(path, *series, options);
        !s.ok()) {
      return s;
    }
    written.push_back(path);
  }
  return written;
}

}  // namespace stylemotion::evaluation
