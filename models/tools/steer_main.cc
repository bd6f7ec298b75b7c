// stylemotion-steer: locomotion control measured on a model, as issue 24
// states it (models/evaluation/steering_course.h, stop_start.h): a 5-point
// course per style and blend, a commanded heading held for 30 s, and a stop,
// stand and start. Writes a Markdown table, a top-down plot of the paths and
// plots of the stops.
//
//   stylemotion-steer --model=models/trained/default_hfcrbm.smm
//     --markdown_out=docs/steering_results.md
//     --plot=docs/img/steering_course.png
//     --data_dir=../shared/data/cmu-subject105 (judge v2 and the stops)
//     --stop_start_plot=docs/img/stop_start_speed.png
//     --stop_start_strip=docs/img/stop_start_strip.png
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "common/file_util.h"
#include "common/program_usage.h"
#include "common/status_macros.h"
#include "models/evaluation/judge.h"
#include "models/evaluation/real_clips.h"
#include "models/evaluation/steering_course.h"
#include "models/evaluation/stop_start.h"
#include "models/io/model_file.h"
#include "models/render/plot.h"

ABSL_FLAG(std::string, model, "models/trained/default_hfcrbm.smm",
          "model file");
ABSL_FLAG(std::string, styles,
          "march=1;quickwalk=1;slowwalk=1;sadwalk=1;sexywalk=1;machowalk=1;"
          "shywalk=1;normalwalk=1;march=0.5,quickwalk=0.5;"
          "sadwalk=0.5,machowalk=0.5;slowwalk=0.5,sexywalk=0.5;"
          "shywalk=0.5,normalwalk=0.5",
          "';'-separated style specs, one course each");
ABSL_FLAG(std::string, seeds, "3,4,5", "RNG seeds, one course per style each");
ABSL_FLAG(std::string, markdown_out, "", "Markdown table to write");
ABSL_FLAG(std::string, plot, "", "PNG of the first seed's paths to write");
ABSL_FLAG(int, plot_paths, 4, "how many styles' paths the plot draws");
ABSL_FLAG(std::string, stop_start_plot, "",
          "PNG of the root speed through a stop and a start (with --data_dir)");
ABSL_FLAG(std::string, stop_start_strip, "",
          "PNG of stick figures through a stop and a start (with --data_dir)");
ABSL_FLAG(std::string, data_dir, "",
          "CMU subject 105 folder: also judge (v2) the steered courses against "
          "straight walks of the same style, seed and length");

namespace stylemotion {
namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "stylemotion-steer: %s\n", message.c_str());
  return 1;
}

std::string CourseRow(const CourseRun& run, uint64_t seed, size_t points) {
  double worst = 0;
  for (double d : run.closest) worst = std::max(worst, d);
  return absl::StrFormat("| %s | %d | %d/%d | %.2f | %.2f | %.1f |", run.style,
                         seed, run.points_reached, points, worst,
                         run.path_ratio, run.seconds);
}

absl::StatusOr<std::unique_ptr<evaluation::Judge>> MakeJudge(
    const StyleModel& model, const std::string& data_dir) {
  auto clips = evaluation::StyleClipsOfModel(model);
  if (!clips.ok()) return clips.status();
  auto real = evaluation::LoadRealClips(data_dir, *clips);
  if (!real.ok()) return real.status();
  auto takes = evaluation::LoadTakePair(data_dir);
  if (!takes.ok()) return takes.status();
  return evaluation::Judge::Create(*std::move(real), *std::move(takes));
}

std::string KeptLine(const StyleKept& kept) {
  return absl::StrFormat(
      "\nJudge v2 on %.0f s clips: steered %d of %d pass (%.1f%%), the same "
      "styles walking straight %d of %d (%.1f%%).\n",
      evaluation::kWindowSeconds, kept.steered_passed, kept.steered_clips,
      100.0 * kept.steered_passed / std::max(1, kept.steered_clips),
      kept.straight_passed, kept.straight_clips,
      100.0 * kept.straight_passed / std::max(1, kept.straight_clips));
}

// Stops and starts per style and seed, against the real clips' standing.
absl::StatusOr<std::string> StopStartTable(
    const evaluation::Judge& judge, std::shared_ptr<const StyleModel> model,
    const std::vector<std::string>& styles,
    const std::vector<uint64_t>& seeds) {
  const std::vector<double> real_jerk =
      evaluation::RealStandingJerk(judge.clips(), judge.measure_settings());
  std::string md = absl::StrFormat(
      "\nStop, stand 4 s, start (served): seconds from the stop command until "
      "the root stays under %.2f m/s; while standing, the largest smoothed "
      "root speed, foot skating, the higher foot's lift above its rest "
      "height and the joints' mean squared jerk (real standing: median "
      "%.3g, max %.3g (rad/s^3)^2 over %d runs); seconds from the start "
      "command to the first step (0.2 m/s) and to 0.9 of the walk's "
      "speed.\n\n| style | seed | stop to still (s) | standing speed (m/s) "
      "| skating (cm/s) | foot lift (cm) | jerk | first step (s) | to pace "
      "(s) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
      evaluation::kStoppedSpeed, evaluation::Median(real_jerk),
      real_jerk.empty() ? 0.0
                        : *std::max_element(real_jerk.begin(), real_jerk.end()),
      real_jerk.size());
  for (const std::string& style : styles) {
    for (uint64_t seed : seeds) {
      evaluation::ServedStopStartOptions options;
      options.rng_seed = seed;
      auto run = evaluation::StopAndStart(model, style,
                                          judge.measure_settings(), options);
      if (!run.ok()) return run.status();
      absl::StrAppend(
          &md, absl::StrFormat(
                   "| %s | %d | %.2f | %.3f | %.2f | %.1f | %.3g | %.2f | "
                   "%.2f |\n",
                   style, seed, run->stop_to_still_seconds,
                   run->standing_root_speed, 100 * run->standing_skating,
                   100 * run->standing_foot_lift, run->standing_jerk,
                   run->start_to_moving_seconds, run->start_to_cruise_seconds));
    }
  }
  return md;
}

// The first seed's stop and start of up to three styles: root speed against
// time, and one style's figures through both.
absl::Status StopStartFigures(const evaluation::Judge& judge,
                              std::shared_ptr<const StyleModel> model,
                              const std::vector<std::string>& styles,
                              uint64_t seed) {
  std::vector<render::Series> series;
  std::vector<render::StripRow> rows;
  evaluation::ServedStopStartOptions options;
  options.rng_seed = seed;
  for (size_t i = 0; i < styles.size() && i < 3; ++i) {
    auto run = evaluation::StopAndStart(model, styles[i],
                                        judge.measure_settings(), options);
    if (!run.ok()) return run.status();
    series.push_back(
        {styles[i], evaluation::SmoothSpeed(run->poses, model->fps)});
    if (i > 0) continue;
    // From 0.2 s before each command, 2 s at one frame every 0.2 s.
    const int lead = static_cast<int>(std::lround(0.2 * model->fps));
    const int length = static_cast<int>(std::lround(2.0 * model->fps));
    rows.push_back({absl::StrCat("stop, ", styles[i]),
                    run->poses.middleRows(run->stop_frame - lead, length)});
    rows.push_back(
        {"start", run->poses.middleRows(run->start_frame - lead, length)});
  }
  if (const std::string out = absl::GetFlag(FLAGS_stop_start_plot);
      !out.empty()) {
    render::LinePlotOptions plot;
    plot.title = absl::StrFormat(
        "Served: stop at %.0f s, start at %.0f s (0.5 s mean root speed)",
        options.walk_seconds, options.walk_seconds + options.stand_seconds);
    plot.x_label = "seconds";
    plot.x_start = 0;
    plot.x_step = 1 / model->fps;
    plot.y_label = "m/s";
    plot.y_min = 0;
    RETURN_IF_ERROR(render::WriteLinePlot(out, series, plot));
  }
  if (const std::string out = absl::GetFlag(FLAGS_stop_start_strip);
      !out.empty()) {
    render::StripOptions strip;
    strip.title =
        "Served stop and start: one frame every 0.2 s from 0.2 s "
        "before the command";
    RETURN_IF_ERROR(
        render::WriteStickFigureStrip(out, model->skeleton, rows, strip));
  }
  return absl::OkStatus();
}

int Run() {
  absl::StatusOr<StyleModel> loaded = ReadModelFile(absl::GetFlag(FLAGS_model));
  if (!loaded.ok()) return Fail(std::string(loaded.status().message()));
  auto model = std::make_shared<const StyleModel>(*std::move(loaded));
  const std::vector<std::string> styles =
      absl::StrSplit(absl::GetFlag(FLAGS_styles), ';', absl::SkipEmpty());
  std::vector<uint64_t> seeds;
  for (absl::string_view s : absl::StrSplit(absl::GetFlag(FLAGS_seeds), ',')) {
    uint64_t seed = 0;
    if (!absl::SimpleAtoi(s, &seed)) return Fail(absl::StrCat("--seeds: ", s));
    seeds.push_back(seed);
  }
  std::string md =
      "| style | seed | points reached | worst closest (m) | path / straight "
      "| seconds |\n|---|---:|---:|---:|---:|---:|\n";
  std::unique_ptr<evaluation::Judge> judge;
  if (const std::string dir = absl::GetFlag(FLAGS_data_dir); !dir.empty()) {
    auto made = MakeJudge(*model, dir);
    if (!made.ok()) return Fail(std::string(made.status().message()));
    judge = *std::move(made);
  }
  StyleKept kept;
  std::vector<render::GroundPath> paths;
  render::PathPlotOptions plot;
  int reached = 0, courses = 0;
  for (const std::string& style : styles) {
    for (uint64_t seed : seeds) {
      CourseOptions options;
      options.rng_seed = seed;
      absl::StatusOr<CourseRun> run = WalkCourse(model, style, options);
      if (!run.ok()) return Fail(std::string(run.status().message()));
      absl::StrAppend(&md, CourseRow(*run, seed, run->points.size()), "\n");
      ++courses;
      if (judge != nullptr) {
        auto k = JudgeSteeredAgainstStraight(*judge, model, *run, seed);
        if (!k.ok()) return Fail(std::string(k.status().message()));
        kept.steered_clips += k->steered_clips;
        kept.steered_passed += k->steered_passed;
        kept.straight_clips += k->straight_clips;
        kept.straight_passed += k->straight_passed;
      }
      if (run->points_reached == static_cast<int>(run->points.size()))
        ++reached;
      if (seed == seeds.front() &&
          static_cast<int>(paths.size()) < absl::GetFlag(FLAGS_plot_paths)) {
        // Relative to the start, so every style's course overlays.
        const auto& p0 = run->points.front();
        render::GroundPath path{style, {}};
        for (const auto& [x, z] : run->path)
          path.points.push_back({x - p0.first, z - p0.second + 4});
        paths.push_back(std::move(path));
        if (plot.waypoints.empty()) plot.waypoints = CourseOptions().offsets;
      }
    }
  }
  absl::StrAppend(&md, "\nCourses with every point reached: ", reached, " of ",
                  courses, ".\n");
  if (judge != nullptr) {
    absl::StrAppend(&md, KeptLine(kept),
                    "\nThe real clips' fastest turn (their turn-arounds), "
                    "degrees over the fastest 3 s, per second:\n\n| style | "
                    "fastest turn (deg/s) |\n|---|---:|\n");
    const evaluation::RealClips& clips = judge->clips();
    for (const evaluation::RealClip& clip : clips.clips) {
      absl::StrAppend(&md, absl::StrFormat("| %s | %.0f |\n", clip.style,
                                           FastestTurnDegreesPerSecond(
                                               clip.poses(), clips.fps)));
    }
  }
  if (judge != nullptr && !model->standing_poses.empty()) {
    auto table = StopStartTable(*judge, model, styles, seeds);
    if (!table.ok()) return Fail(std::string(table.status().message()));
    absl::StrAppend(&md, *table);
    if (absl::Status s = StopStartFigures(*judge, model, styles, seeds.front());
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
  }
  absl::StrAppend(&md,
                  "\n| style | heading error, median (deg) | drift (deg/s) "
                  "|\n|---|---:|---:|\n");
  for (const std::string& style : styles) {
    absl::StatusOr<HeadingRun> run = HoldHeading(model, style);
    if (!run.ok()) return Fail(std::string(run.status().message()));
    absl::StrAppend(&md, absl::StrFormat("| %s | %.1f | %.2f |\n", style,
                                         run->median_error_degrees,
                                         run->drift_degrees_per_second));
  }
  std::fputs(md.c_str(), stdout);
  if (const std::string out = absl::GetFlag(FLAGS_markdown_out); !out.empty()) {
    if (absl::Status s = WriteFileAtomically(out, md); !s.ok())
      return Fail(std::string(s.message()));
  }
  if (const std::string out = absl::GetFlag(FLAGS_plot); !out.empty()) {
    plot.title = "Served walks steered through a 5-point course (top view)";
    if (absl::Status s = render::WritePathPlot(out, paths, plot); !s.ok())
      return Fail(std::string(s.message()));
  }
  return reached == courses ? 0 : 3;
}

}  // namespace
}  // namespace stylemotion

int main(int argc, char** argv) {
  stylemotion::SetProgramUsage(
      "Measures steering: waypoint courses and a held heading.", __FILE__);
  stylemotion::ParseCommandLine(argc, argv);
  return stylemotion::Run();
}
