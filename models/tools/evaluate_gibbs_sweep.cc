#include "models/tools/evaluate_gibbs_sweep.h"

#include <cstdio>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "models/render/plot.h"

namespace stylemotion::evaluation {

absl::StatusOr<std::vector<GibbsSweepPoint>> RunGibbsSweep(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    ExperimentOptions experiment, const std::vector<int>& counts) {
  std::vector<GibbsSweepPoint> points;
  for (int count : counts) {
    if (count <= 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--gibbs_sweep: ", count, " is not a positive iteration count"));
    }
    std::fprintf(stderr, "gibbs sweep: %d iterations ...\n", count);
    experiment.generation.gibbs_iterations = count;
    absl::StatusOr<ExperimentResult> result =
        RunExperiment(fcrbm, hfcrbm, judge, experiment);
    if (!result.ok()) return result.status();
    points.push_back({count, std::move(result->summaries)});
  }
  return points;
}

std::string GibbsSweepToMarkdown(const std::vector<GibbsSweepPoint>& points) {
  std::string out =
      "| Gibbs iterations | Approach | Success | Per seed | One-hot | Net "
      "speed / real blend's | Heading drift (deg/s) | Jitter / real | Foot "
      "skating (m/s) |\n|---:|---|---:|---|---:|---:|---:|---:|---:|\n";
  for (const GibbsSweepPoint& point : points) {
    for (const ApproachSummary& s : point.summaries) {
      std::vector<std::string> seeds;
      for (double r : s.seed_success_rates) {
        seeds.push_back(absl::StrFormat("%.1f", 100 * r));
      }
      absl::StrAppendFormat(
          &out,
          "| %d | %s | %.1f%% | %s | %d/%d | %.2f (%.2f) | %.1f (%.1f) | "
          "%.2f (%.2f) | %.3f |\n",
          point.gibbs_iterations, ApproachTitle(s.approach),
          100 * s.success_rate, absl::StrJoin(seeds, " / "),
          s.one_hot_successes, s.one_hot_runs, s.median_net_speed_ratio,
          s.min_net_speed_ratio, s.median_heading_drift, s.max_heading_drift,
          s.median_jitter_ratio, s.max_jitter_ratio, s.median_foot_skating);
    }
  }
  return out;
}

absl::Status WriteGibbsSweepPlot(const std::vector<GibbsSweepPoint>& points,
                                 const std::string& path) {
  if (points.empty()) return absl::InvalidArgumentError("no sweep points");
  // The approaches with any success (raw output is at 0% everywhere and
  // only hides the others).
  std::vector<size_t> shown;
  for (size_t a = 0; a < points[0].summaries.size(); ++a) {
    for (const GibbsSweepPoint& point : points) {
      const ApproachSummary& s = point.summaries[a];
      if (s.blend_successes > 0 || s.one_hot_successes > 0) {
        shown.push_back(a);
        break;
      }
    }
  }
  std::vector<render::Series> series;
  for (size_t a : shown) {
    // One approach: the legend needs no name for it.
    const std::string name =
        shown.size() == 1
            ? ""
            : absl::StrCat(ApproachToString(points[0].summaries[a].approach),
                           " ");
    render::Series blends{absl::StrCat(name, "blends"), {}};
    render::Series one_hot{absl::StrCat(name, "one-hot clips"), {}};
    for (const GibbsSweepPoint& point : points) {
      const ApproachSummary& s = point.summaries[a];
      blends.values.push_back(100 * s.success_rate);
      one_hot.values.push_back(
          s.one_hot_runs > 0 ? 100.0 * s.one_hot_successes / s.one_hot_runs
                             : 0);
    }
    series.push_back(std::move(blends));
    if (points[0].summaries[a].one_hot_runs > 0) {
      series.push_back(std::move(one_hot));
    }
  }
  if (series.empty()) series.push_back({"every approach: 0%", {0}});
  render::LinePlotOptions options;
  options.title =
      shown.size() == 1
          ? absl::StrCat(ApproachTitle(points[0].summaries[shown[0]].approach),
                         ": judge v2 success")
          : "Judge v2 success";
  options.x_label = "Gibbs iterations per frame (evenly spaced, not to scale)";
  options.y_label = "success (%)";
  options.y_min = 0;
  options.y_max = 100;
  for (const GibbsSweepPoint& point : points) {
    options.x_labels.push_back(absl::StrCat(point.gibbs_iterations));
  }
  return render::WriteLinePlot(path, series, options);
}

}  // namespace stylemotion::evaluation
