// Small PNG figures drawn with cairo: line plots (training curves) and strips
// of stick figures (generated motion), for docs/. Not used by the server.
#ifndef STYLEMOTION_MODELS_RENDER_PLOT_H_
#define STYLEMOTION_MODELS_RENDER_PLOT_H_

#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "models/math/eigen_types.h"
#include "models/mocap/skeleton.h"

namespace stylemotion::render {

struct Series {
  std::string name;
  std::vector<double> values;  // y at x = 1, 2, ...
};

struct LinePlotOptions {
  std::string title;
  std::string x_label = "epoch";
  // The x of values[0] and the x between values, for the tick labels.
  double x_start = 1, x_step = 1;
  // When set, one label per value instead (a categorical axis, evenly spaced
  // whatever the labels say: say so in x_label).
  std::vector<std::string> x_labels;
  std::string y_label;
  bool log_y = false;
  // The y range; NaN: from the data.
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  int width = 720;
  int height = 360;
};

absl::Status WriteLinePlot(const std::string& png_path,
                           const std::vector<Series>& series,
                           const LinePlotOptions& options);

// One labelled row of frames: `poses` rows drawn left to right, every
// `stride`-th.
struct StripRow {
  std::string label;
  MatrixD poses;
};

struct StripOptions {
  std::string title;
  int frames_per_row = 10;
  int stride = 6;         // pose rows between drawn frames
  int cell_pixels = 110;  // width and height of one frame
};

// Side view (the walking direction to the right, up is up), each figure centred
// on its root so the rows line up; left limbs blue, right limbs red.
absl::Status WriteStickFigureStrip(const std::string& png_path,
                                   const mocap::Skeleton& skeleton,
                                   const std::vector<StripRow>& rows,
                                   const StripOptions& options);

// Top-down paths on the ground plane (native x to the right, z up the page),
// one colour per path, with numbered waypoints and their arrival circles.
struct GroundPath {
  std::string name;
  std::vector<std::pair<double, double>> points;  // (x, z), metres
};
struct PathPlotOptions {
  std::string title;
  std::vector<std::pair<double, double>> waypoints;
  double arrival_radius = 0.25;
  int size_pixels = 560;
};
absl::Status WritePathPlot(const std::string& png_path,
                           const std::vector<GroundPath>& paths,
                           const PathPlotOptions& options);

}  // namespace stylemotion::render

#endif  // STYLEMOTION_MODELS_RENDER_PLOT_H_
