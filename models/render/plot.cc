#include "models/render/plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "models/render/png_file.h"

namespace stylemotion::render {
namespace {

constexpr double kColors[][3] = {{0.12, 0.47, 0.71}, {0.84, 0.15, 0.16},
                                 {0.17, 0.63, 0.17}, {1.00, 0.50, 0.05},
                                 {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29},
                                 {0.89, 0.47, 0.76}, {0.50, 0.50, 0.50}};

// Owns a cairo image surface and context, and writes them out once.
class Canvas {
 public:
  Canvas(int width, int height)
      : surface_(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height)),
        cr_(cairo_create(surface_)) {
    cairo_set_source_rgb(cr_, 1, 1, 1);
    cairo_paint(cr_);
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           CAIRO_FONT_WEIGHT_NORMAL);
  }
  ~Canvas() {
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
  }
  cairo_t* cr() { return cr_; }
  absl::Status Write(const std::string& path) {
    return WritePngAtomically(surface_, path);
  }

 private:
  cairo_surface_t* surface_;
  cairo_t* cr_;
};

void Text(cairo_t* cr, double x, double y, const std::string& text, double size,
          bool centred = false) {
  cairo_set_font_size(cr, size);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  cairo_move_to(cr, centred ? x - extents.width / 2 : x, y);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_show_text(cr, text.c_str());
}

}  // namespace

absl::Status WriteLinePlot(const std::string& png_path,
                           const std::vector<Series>& series,
                           const LinePlotOptions& o) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  size_t longest = 0;
  for (const Series& s : series) {
    for (double v : s.values) {
      if (!std::isfinite(v) || (o.log_y && v <= 0)) continue;
      const double y = o.log_y ? std::log10(v) : v;
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    longest = std::max(longest, s.values.size());
  }
  if (longest == 0 || !(hi >= lo))
    return absl::InvalidArgumentError("nothing to plot");
  if (o.log_y && !(std::isnan(o.y_min) || o.y_min > 0))
    return absl::InvalidArgumentError("a log y axis needs y_min > 0");
  if (std::isfinite(o.y_min)) lo = o.log_y ? std::log10(o.y_min) : o.y_min;
  if (std::isfinite(o.y_max)) hi = o.log_y ? std::log10(o.y_max) : o.y_max;
  if (!(hi >= lo)) return absl::InvalidArgumentError("y_max is below y_min");
  if (hi == lo) hi = lo + 1;
  Canvas canvas(o.width, o.height);
  cairo_t* cr = canvas.cr();
  const double left = 70, right = o.width - 20, top = 40,
               bottom = o.height - 50;
  auto px = [&](double x) {
    return left + (right - left) * (x - 1) / std::max<size_t>(1, longest - 1);
  };
  auto py = [&](double v) {
    const double y = o.log_y ? std::log10(v) : v;
    return bottom - (bottom - top) * (y - lo) / (hi - lo);
  };
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, left, top, right - left, bottom - top);
  cairo_stroke(cr);
  // Epochs are whole numbers: no "75.8" on their axis.
  const bool integral_x =
      o.x_start == std::round(o.x_start) && o.x_step == std::round(o.x_step);
  for (int i = 0; i <= 4; ++i) {
    const double y = lo + (hi - lo) * i / 4;
    const double value = o.log_y ? std::pow(10, y) : y;
    const double yy = bottom - (bottom - top) * i / 4;
    Text(cr, 8, yy + 4, absl::StrFormat("%.3g", value), 11);
    if (!o.x_labels.empty()) continue;
    const double x = 1 + (longest - 1) * i / 4.0;
    Text(cr, px(x), bottom + 16,
         integral_x ? absl::StrFormat("%.0f", o.x_start + (x - 1) * o.x_step)
                    : absl::StrFormat("%.3g", o.x_start + (x - 1) * o.x_step),
         11, true);
  }
  for (size_t i = 0; i < o.x_labels.size() && i < longest; ++i) {
    Text(cr, px(static_cast<double>(i + 1)), bottom + 16, o.x_labels[i], 11,
         true);
  }
  Text(cr, o.width / 2.0, 24, o.title, 15, true);
  Text(cr, o.width / 2.0, o.height - 14, o.x_label, 12, true);
  Text(cr, 8, top - 8, o.y_label, 12);
  for (size_t k = 0; k < series.size(); ++k) {
    const auto& c = kColors[k % 8];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 2);
    bool started = false;
    for (size_t i = 0; i < series[k].values.size(); ++i) {
      const double v = series[k].values[i];
      if (!std::isfinite(v) || (o.log_y && v <= 0)) continue;
      if (started) {
        cairo_line_to(cr, px(i + 1), py(v));
      } else {
        cairo_move_to(cr, px(i + 1), py(v));
        started = true;
      }
    }
    cairo_stroke(cr);
  }
  // The legend last, on a light box, so no line hides it.
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, right - 206, top + 4, 200,
                  18.0 * static_cast<double>(series.size()));
  cairo_fill(cr);
  for (size_t k = 0; k < series.size(); ++k) {
    const auto& c = kColors[k % 8];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_rectangle(cr, right - 200, top + 10 + 18 * k, 14, 4);
    cairo_fill(cr);
    Text(cr, right - 180, top + 16 + 18 * k, series[k].name, 12);
  }
  return canvas.Write(png_path);
}

absl::Status WriteStickFigureStrip(const std::string& png_path,
                                   const mocap::Skeleton& skeleton,
                                   const std::vector<StripRow>& rows,
                                   const StripOptions& o) {
  if (rows.empty()) return absl::InvalidArgumentError("no rows to draw");
  const int label_width = 150, title_height = o.title.empty() ? 0 : 30;
  Canvas canvas(label_width + o.frames_per_row * o.cell_pixels,
                title_height + static_cast<int>(rows.size()) * o.cell_pixels);
  cairo_t* cr = canvas.cr();
  if (!o.title.empty()) Text(cr, 10, 20, o.title, 15);
  const double scale =
      o.cell_pixels / 2.2;  // metres -> pixels: a 1.7 m figure fits
  for (size_t r = 0; r < rows.size(); ++r) {
    const double row_top = title_height + r * o.cell_pixels;
    Text(cr, 8, row_top + o.cell_pixels / 2.0, rows[r].label, 12);
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_move_to(cr, label_width, row_top + o.cell_pixels - 8);
    cairo_line_to(cr, label_width + o.frames_per_row * o.cell_pixels,
                  row_top + o.cell_pixels - 8);
    cairo_stroke(cr);
    for (int k = 0; k < o.frames_per_row; ++k) {
      const int t = k * o.stride;
      if (t >= rows[r].poses.rows()) break;
      const double* pose = rows[r].poses.row(t).data();
      const std::vector<Vec3> joints =
          mocap::JointWorldPositions(skeleton, pose);
      // Side view: project onto the plane spanned by the body's heading and up.
      const Mat3 root =
          mocap::ExpMapToRotation(Vec3(pose[3], pose[4], pose[5]));
      Vec3 hips = root.col(0);
      hips.y() = 0;
      const Vec3 forward = hips.normalized().cross(Vec3::UnitY());
      const Vec3 origin(pose[0], 0, pose[2]);
      const double cx = label_width + (k + 0.5) * o.cell_pixels;
      const double ground = row_top + o.cell_pixels - 8;
      auto project = [&](const Vec3& p, double* x, double* y) {
        *x = cx + scale * (p - origin).dot(forward);
        *y = ground - scale * p.y();
      };
      for (int b = 1; b < skeleton.num_bones(); ++b) {
        const int parent = skeleton.bones[b].parent;
        const std::string& name = skeleton.bones[b].name;
        const bool left = !name.empty() && name[0] == 'l' &&
                          name != "lowerback" && name != "lowerneck";
        const bool right = !name.empty() && name[0] == 'r';
        if (left) {
          cairo_set_source_rgb(cr, 0.12, 0.35, 0.85);
        } else if (right) {
          cairo_set_source_rgb(cr, 0.85, 0.15, 0.15);
        } else {
          cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
        }
        double x0, y0, x1, y1;
        project(joints[parent], &x0, &y0);
        project(joints[b], &x1, &y1);
        cairo_set_line_width(cr, 2);
        cairo_move_to(cr, x0, y0);
        cairo_line_to(cr, x1, y1);
        cairo_stroke(cr);
      }
    }
  }
  return canvas.Write(png_path);
}

absl::Status WritePathPlot(const std::string& png_path,
                           const std::vector<GroundPath>& paths,
                           const PathPlotOptions& o) {
  double x_lo = 1e9, x_hi = -1e9, z_lo = 1e9, z_hi = -1e9;
  auto extend = [&](double x, double z) {
    x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
    z_lo = std::min(z_lo, z), z_hi = std::max(z_hi, z);
  };
  for (const GroundPath& p : paths)
    for (const auto& [x, z] : p.points) extend(x, z);
  for (const auto& [x, z] : o.waypoints) extend(x, z);
  if (!(x_hi >= x_lo)) return absl::InvalidArgumentError("no path to plot");
  const double margin = 50, legend = 22.0 * paths.size() + 40;
  const double span = std::max({x_hi - x_lo, z_hi - z_lo, 1.0}) + 1;
  const double scale = (o.size_pixels - 2 * margin) / span;
  Canvas canvas(o.size_pixels, static_cast<int>(o.size_pixels + legend));
  cairo_t* cr = canvas.cr();
  auto to_px = [&](double x, double z, double* px, double* py) {
    *px = margin + (x - x_lo + 0.5) * scale;
    *py = margin + (z_hi + 0.5 - z) * scale;  // z up the page
  };
  Text(cr, o.size_pixels / 2.0, 28, o.title, 15, /*centred=*/true);
  for (size_t i = 0; i < o.waypoints.size(); ++i) {
    double px, py;
    to_px(o.waypoints[i].first, o.waypoints[i].second, &px, &py);
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_arc(cr, px, py, o.arrival_radius * scale, 0, 2 * M_PI);
    cairo_fill(cr);
    Text(cr, px + 6, py - 6, absl::StrCat(i + 1), 13);
  }
  for (size_t k = 0; k < paths.size(); ++k) {
    const auto& c = kColors[k % 8];
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_set_line_width(cr, 1.5);
    for (size_t t = 0; t < paths[k].points.size(); ++t) {
      double px, py;
      to_px(paths[k].points[t].first, paths[k].points[t].second, &px, &py);
      if (t == 0) {
        cairo_move_to(cr, px, py);
      } else {
        cairo_line_to(cr, px, py);
      }
    }
    cairo_stroke(cr);
    const double y = o.size_pixels + 22.0 * k + 10;
    cairo_rectangle(cr, margin, y - 9, 18, 4);
    cairo_fill(cr);
    Text(cr, margin + 26, y, paths[k].name, 13);
  }
  Text(cr, margin, o.size_pixels + legend - 8,
       absl::StrFormat("1 m = %.0f px; grey: the %.2f m arrival radius", scale,
                       o.arrival_radius),
       12);
  return canvas.Write(png_path);
}

}  // namespace stylemotion::render
