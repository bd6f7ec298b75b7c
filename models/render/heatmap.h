// Heat maps of a matrix of values as PNG (cairo), for the evaluation report's 8
// x 8 grids of outcomes. Not used by the server.
#ifndef STYLEMOTION_MODELS_RENDER_HEATMAP_H_
#define STYLEMOTION_MODELS_RENDER_HEATMAP_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "models/math/eigen_types.h"

namespace stylemotion::render {

struct HeatMapOptions {
  std::string title;
  std::string row_axis;     // e.g. "seed style a"
  std::string column_axis;  // e.g. "style b"
  double min_value = 0;     // drawn red
  double max_value = 1;     // drawn green
  int cell_pixels = 64;
};

// values(r, c) is drawn in cell (r, c) with text(r)(c) on it; a NaN value is an
// empty grey cell. `text` may be empty (no labels on the cells).
absl::Status WriteHeatMap(const std::string& png_path,
                          const std::vector<std::string>& row_labels,
                          const std::vector<std::string>& column_labels,
                          const MatrixD& values,
                          const std::vector<std::vector<std::string>>& text,
                          const HeatMapOptions& options);

}  // namespace stylemotion::render

#endif  // STYLEMOTION_MODELS_RENDER_HEATMAP_H_
