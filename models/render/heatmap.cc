#include "models/render/heatmap.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "models/render/png_file.h"

namespace stylemotion::render {
namespace {

// Red (0) -> yellow (0.5) -> green (1).
void ValueColor(double t, double* r, double* g, double* b) {
  t = std::clamp(t, 0.0, 1.0);
  if (t < 0.5) {
    *r = 0.86;
    *g = 0.25 + 1.2 * t;
    *b = 0.22;
  } else {
    *r = 0.86 - 1.4 * (t - 0.5);
    *g = 0.85 - 0.2 * (t - 0.5);
    *b = 0.22 + 0.1 * (t - 0.5);
  }
}

void Text(cairo_t* cr, double x, double y, const std::string& text, double size,
          double align_x, double align_y, double angle = 0) {
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, -align_x * e.width - e.x_bearing,
                -align_y * e.height - e.y_bearing);
  cairo_show_text(cr, text.c_str());
  cairo_restore(cr);
}

}  // namespace

absl::Status WriteHeatMap(const std::string& png_path,
                          const std::vector<std::string>& row_labels,
                          const std::vector<std::string>& column_labels,
                          const MatrixD& values,
                          const std::vector<std::vector<std::string>>& text,
                          const HeatMapOptions& options) {
  const int rows = static_cast<int>(values.rows());
  const int cols = static_cast<int>(values.cols());
  if (rows == 0 || cols == 0 || static_cast<int>(row_labels.size()) != rows ||
      static_cast<int>(column_labels.size()) != cols) {
    return absl::InvalidArgumentError(
        absl::StrCat("heat map of ", rows, " x ", cols,
                     " values needs as many labels; got ", row_labels.size(),
                     " row and ", column_labels.size(), " column labels"));
  }
  if (!text.empty() && static_cast<int>(text.size()) != rows) {
    return absl::InvalidArgumentError(
        "heat map text must have one row per value row");
  }
  if (!(options.max_value > options.min_value) || options.cell_pixels < 8) {
    return absl::InvalidArgumentError(
        "HeatMapOptions: need max_value > min_value and cell_pixels >= 8");
  }
  const int cell = options.cell_pixels;
  const int left = 120, top = 60 + 0, right = 20, bottom = 110;
  const int width = left + cols * cell + right;
  const int height = top + rows * cell + bottom;
  cairo_surface_t* surface =
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         CAIRO_FONT_WEIGHT_NORMAL);

  cairo_set_source_rgb(cr, 0, 0, 0);
  Text(cr, width / 2.0, 22, options.title, 15, 0.5, 0.5);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double x = left + c * cell, y = top + r * cell;
      const double v = values(r, c);
      double red = 0.85, green = 0.85, blue = 0.85;
      if (std::isfinite(v)) {
        ValueColor(
            (v - options.min_value) / (options.max_value - options.min_value),
            &red, &green, &blue);
      }
      cairo_set_source_rgb(cr, red, green, blue);
      cairo_rectangle(cr, x, y, cell, cell);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 1, 1, 1);
      cairo_set_line_width(cr, 1.5);
      cairo_rectangle(cr, x, y, cell, cell);
      cairo_stroke(cr);
      if (!text.empty() && c < static_cast<int>(text[r].size())) {
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        Text(cr, x + cell / 2.0, y + cell / 2.0, text[r][c], cell * 0.22, 0.5,
             0.5);
      }
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    Text(cr, left - 6, top + (r + 0.5) * cell, row_labels[r], 12, 1, 0.5);
  }
  for (int c = 0; c < cols; ++c) {
    Text(cr, left + (c + 0.5) * cell, top + rows * cell + 6, column_labels[c],
         12, 1, 0.5, -M_PI / 3);
  }
  Text(cr, left + cols * cell / 2.0, height - 14, options.column_axis, 13, 0.5,
       0.5);
  Text(cr, 14, top + rows * cell / 2.0, options.row_axis, 13, 0.5, 0.5,
       -M_PI / 2);

  cairo_destroy(cr);
  const absl::Status written = WritePngAtomically(surface, png_path);
  cairo_surface_destroy(surface);
  return written;
}

}  // namespace stylemotion::render
