// stylemotion-evaluate: the paper's experiment with the automatic judge
// (judge v2, docs/EVALUATION.md).
//
//   stylemotion-evaluate --hfcrbm=models/trained/default_hfcrbm.smm
//       --fcrbm=models/trained/default_fcrbm.smm
//       --data_dir=../shared/data/cmu-subject105
//       --json_out=docs/evaluation_results.json
//       --markdown_out=docs/evaluation_results.md
//       --heatmap_dir=docs/img --position_plot=docs/img/style_position_5050.png
//
// Runs every approach on every ordered pair of the models' styles (50/50,
// seeded by the first style) for --seeds RNG seeds, plus the one-hot
// reconstructions, judges each clip (models/evaluation/judge.h) and writes
// JSON, markdown tables and one heat map per approach.
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "common/file_util.h"
#include "common/program_usage.h"
#include "models/evaluation/experiment.h"
#include "models/evaluation/judge.h"
#include "models/evaluation/pair_separation.h"
#include "models/evaluation/real_clips.h"
#include "models/evaluation/reconstruction.h"
#include "models/evaluation/weight_sweep.h"
#include "models/io/model_file.h"
#include "models/render/heatmap.h"
#include "models/render/plot.h"
#include "models/tools/evaluate_gibbs_sweep.h"
#include "models/tools/evaluate_plots.h"

ABSL_FLAG(std::string, hfcrbm, "models/trained/default_hfcrbm.smm",
          "HFCRBM model file");
ABSL_FLAG(std::string, fcrbm, "models/trained/default_fcrbm.smm",
          "FCRBM model file");
ABSL_FLAG(std::string, data_dir, "",
          "folder with the ASF and the styles' AMC files (default: "
          "$STYLEMOTION_DATA_DIR)");
ABSL_FLAG(std::string, styles, "",
          "comma-separated styles to blend (default: all)");
ABSL_FLAG(
    std::string, approaches, "",
    "comma-separated subset of fcrbm_label, fcrbm_multipath, hfcrbm_label, "
    "hfcrbm_multipath, animation_blend (default: all)");
ABSL_FLAG(int, seeds, 3, "RNG seeds per configuration (1..seeds)");
ABSL_FLAG(double, seconds, 10, "seconds of motion judged after the seed");
ABSL_FLAG(int, gibbs_iterations, 0,
          "Gibbs iterations per frame (0: each model's default)");
ABSL_FLAG(bool, mean_field, false,
          "Gibbs chains pass hidden probabilities instead of samples");
ABSL_FLAG(double, seed_position, 0,
          "where the seed window starts in style a's seed clip: 0 = its "
          "first frame, 1 = as late as it fits");
ABSL_FLAG(int, threads, 2, "worker threads");
ABSL_FLAG(bool, one_hot, true, "also run the one-hot reconstructions");
ABSL_FLAG(bool, served, true,
          "also judge each model clip after the server's foot-contact cleanup, "
          "in rows of its own");
ABSL_FLAG(bool, served_hold_planted_feet, false,
          "the served rows' cleanup also holds planted feet with leg IK, as "
          "the server does for sessions that ask for hold_planted_feet "
          "(default: its root stage only, the server's default)");
ABSL_FLAG(bool, served_hold_heading, true,
          "the served rows' cleanup holds the heading (heading_hold.h), as the "
          "server does by default");
ABSL_FLAG(bool, served_keep_model_speed, true,
          "the served rows' root stage keeps the model's mean pace, as the "
          "server does by default");
ABSL_FLAG(bool, served_smooth_pose, true,
          "the served rows' pose is smoothed (pose_smoothing.h), as the server "
          "does by default");
ABSL_FLAG(double, served_min_speed_fraction, 0.9,
          "with --served_keep_model_speed: the fraction of the model's mean "
          "pace the served root keeps at least (the server's default 0.9)");
ABSL_FLAG(std::string, json_out, "",
          "JSON file to write (every run and the summaries)");
ABSL_FLAG(std::string, markdown_out, "",
          "markdown file to write (the report's tables)");
ABSL_FLAG(std::string, heatmap_dir, "", "folder for heatmap_<approach>.png");
ABSL_FLAG(bool, sweep_served, false,
          "--sweep_weights judges the model clips served (after the cleanup "
          "the served rows use)");
ABSL_FLAG(std::string, weight_plot, "",
          "prefix P: P_net_speed.png and P_ankle_lift.png, the net speed and "
          "ankle lift of --weight_plot_pair blended at weights 0, 0.1, ... 1: "
          "the real linear blend and HFCRBM multi-path, raw and served");
ABSL_FLAG(std::string, weight_plot_pair, "march:quickwalk",
          "a:b for --weight_plot (the weight is b's)");
ABSL_FLAG(std::string, position_plot, "",
          "PNG of every 50/50 pair's style-space position (C4), seed 1: the "
          "real linear blend, HFCRBM multi-path and the band that passes");
ABSL_FLAG(bool, bottom_reconstruction, false,
          "instead of the experiment, measure the foot skating of the HFCRBM's "
          "seed clips after its reduced CRBM encodes and decodes them");
ABSL_FLAG(std::string, sweep_weights, "",
          "instead of the experiment, sweep the blend weight of style a over "
          "these values (e.g. 0.1,0.3,0.5,0.7,0.9) and report how the style "
          "classifier sees the blends; --approaches defaults to "
          "hfcrbm_multipath,animation_blend, one seed");
ABSL_FLAG(std::string, posterior_pairs, "",
          "instead of the experiment, show how the style classifier sees "
          "50/50 blends of these ordered pairs (a:b,... or all), HFCRBM "
          "multi-path against animation blending, RNG seed 1: how far their "
          "windows sit from the a-b boundary and how much they swing about "
          "it (a table), and with --posterior_plot_dir P(a) and P(b) window "
          "by window");
ABSL_FLAG(std::string, posterior_plot_dir, "",
          "folder for posteriors_<a>_<b>_<approach>.png (--posterior_pairs)");
ABSL_FLAG(double, classifier_window_seconds, 1.0,
          "the issue-4 classifier's window (the diagnostic C4 v1 column), for "
          "measuring how much it depends on it; the judge uses 1 s");
ABSL_FLAG(std::string, gibbs_sweep, "",
          "comma-separated Gibbs iteration counts (e.g. 1,2,3,5,10,30,50,100): "
          "the experiment at each, one table row per count and approach "
          "(--markdown_out), and --gibbs_sweep_plot");
ABSL_FLAG(std::string, gibbs_sweep_plot, "",
          "--gibbs_sweep: PNG of success against the count");
ABSL_FLAG(std::string, markdown_image_dir, "img",
          "how the markdown refers to --heatmap_dir");

namespace stylemotion::evaluation {
namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "stylemotion-evaluate: %s\n", message.c_str());
  return 1;
}

// Prints a report's markdown and writes it to --markdown_out if given; the
// exit code.
int PrintAndWriteMarkdown(const std::string& markdown) {
  std::printf("%s", markdown.c_str());
  if (absl::GetFlag(FLAGS_markdown_out).empty()) return 0;
  if (absl::Status s =
          WriteFileAtomically(absl::GetFlag(FLAGS_markdown_out), markdown);
      !s.ok()) {
    return Fail(std::string(s.message()));
  }
  return 0;
}

absl::Status WriteHeatMaps(const ExperimentResult& result,
                           const std::string& dir) {
  for (const ApproachSummary& s : result.summaries) {
    const int n = static_cast<int>(result.styles.size());
    MatrixD values(n, n);
    std::vector<std::vector<std::string>> text(n, std::vector<std::string>(n));
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const int k = s.grid(i, j);
        values(i, j) =
            k < 0 ? std::nan("") : static_cast<double>(k) / result.seeds;
        text[i][j] = k < 0 ? "" : absl::StrCat(k, "/", result.seeds);
      }
    }
    render::HeatMapOptions options;
    options.title =
        absl::StrFormat("%s: %.1f%% of blends pass", ApproachTitle(s.approach),
                        100 * s.success_rate);
    options.row_axis = "seed style a";
    options.column_axis = "style b (diagonal: one-hot a)";
    const std::string path =
        absl::StrCat(dir, "/heatmap_", ApproachToString(s.approach), ".png");
    if (absl::Status st = render::WriteHeatMap(
            path, result.styles, result.styles, values, text, options);
        !st.ok()) {
      return st;
    }
  }
  return absl::OkStatus();
}

// --weight_plot: evaluate_plots.h's weight plots of --weight_plot_pair.
int RunWeightPlot(std::shared_ptr<const StyleModel> fcrbm,
                  std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
                  const ExperimentOptions& experiment) {
  const auto styles = ParseStylePair(judge.clips(), "weight_plot_pair",
                                     absl::GetFlag(FLAGS_weight_plot_pair));
  if (!styles.ok()) return Fail(std::string(styles.status().message()));
  const auto written =
      WriteWeightPlots(fcrbm, hfcrbm, judge, experiment, styles->first,
                       styles->second, absl::GetFlag(FLAGS_weight_plot));
  if (!written.ok()) return Fail(std::string(written.status().message()));
  for (const std::string& path : *written) {
    std::fprintf(stderr, "wrote %s\n", path.c_str());
  }
  return 0;
}

// --sweep_weights: the weight sweep (weight_sweep.h) with the experiment's
// styles, approaches (default: HFCRBM multi-path and animation blending),
// Gibbs iterations and threads.
// --posterior_pairs: how the classifier sees a blend over time.
int RunPosteriorPairs(std::shared_ptr<const StyleModel> fcrbm,
                      std::shared_ptr<const StyleModel> hfcrbm,
                      const Judge& judge, const ExperimentOptions& experiment) {
  const std::string dir = absl::GetFlag(FLAGS_posterior_plot_dir);
  const RealClips& clips = judge.clips();
  const StyleClassifier& classifier = judge.classifier();
  const int frames =
      static_cast<int>(std::lround(experiment.seconds * clips.fps));
  std::vector<std::string> pairs = absl::StrSplit(
      absl::GetFlag(FLAGS_posterior_pairs), ',', absl::SkipWhitespace());
  if (pairs == std::vector<std::string>{"all"}) {
    pairs.clear();
    for (const RealClip& a : clips.clips) {
      for (const RealClip& b : clips.clips) {
        if (&a != &b) pairs.push_back(absl::StrCat(a.style, ":", b.style));
      }
    }
  }
  if (pairs.empty()) {
    return Fail("--posterior_pairs names no pair; give a:b,... or all");
  }
  std::vector<PairSeparationRow> rows;
  for (const std::string& pair : pairs) {
    const std::vector<std::string> names = absl::StrSplit(pair, ':');
    const auto styles = ParseStylePair(clips, "posterior_pairs", pair);
    if (!styles.ok()) return Fail(std::string(styles.status().message()));
    const auto [a, b] = *styles;
    for (Approach approach :
         {Approach::kHfcrbmMultiPath, Approach::kAnimationBlend}) {
      const absl::StatusOr<MatrixD> poses =
          BlendClip(approach, clips, fcrbm, hfcrbm, a, b,
                    /*weight_a=*/0.5,
                    /*seed=*/1, frames, experiment.generation);
      if (!poses.ok()) return Fail(std::string(poses.status().message()));
      const std::vector<ClassifiedWindow> windows =
          classifier.ClassifiedWindows(*poses);
      rows.push_back({ApproachToString(approach), names[0], names[1],
                      SeparatePair(windows, a, b)});
      const PairSeparation& separation = rows.back().separation;
      std::fprintf(stderr,
                   "%s %s x %s: log-odds mean %.1f, std %.1f, %.0f%% of %d "
                   "windows on %s's side\n",
                   ApproachToString(approach), names[0].c_str(),
                   names[1].c_str(), separation.mean_log_odds,
                   separation.stddev_log_odds, 100 * separation.fraction_on_a,
                   separation.windows, names[0].c_str());
      if (dir.empty()) continue;
      std::vector<render::Series> series;
      for (int style : {a, b}) {
        render::Series s;
        s.name = absl::StrCat("P(", clips.clips[style].style, ")");
        // Standing windows do not count for C4; leave them out.
        for (const ClassifiedWindow& w : windows)
          s.values.push_back(w.moving ? w.posterior[style] : std::nan(""));
        series.push_back(std::move(s));
      }
      render::LinePlotOptions options;
      options.title = absl::StrFormat("%s: %s x %s, 50/50, seeded by %s",
                                      approach == Approach::kAnimationBlend
                                          ? "Linear blend"
                                          : "HFCRBM multi-path",
                                      names[0], names[1], names[0]);
      options.x_label = "start of the 1 s window (s after the seed)";
      options.y_label = "posterior";
      options.x_start = 0;
      options.x_step = classifier.hop_frames() / clips.fps;
      options.y_min = 0;
      options.y_max = 1;
      options.width = 640;
      options.height = 260;
      const std::string path =
          absl::StrCat(dir, "/posteriors_", names[0], "_", names[1], "_",
                       ApproachToString(approach), ".png");
      if (absl::Status s = render::WriteLinePlot(path, series, options);
          !s.ok()) {
        return Fail(std::string(s.message()));
      }
      std::fprintf(stderr, "wrote %s\n", path.c_str());
    }
  }
  return PrintAndWriteMarkdown(
      PairSeparationToMarkdown(rows, kMinBlendStyleProbability));
}

int RunSweep(std::shared_ptr<const StyleModel> fcrbm,
             std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
             const ExperimentOptions& experiment) {
  WeightSweepOptions options;
  options.weights.clear();
  const std::vector<std::string> weights = absl::StrSplit(
      absl::GetFlag(FLAGS_sweep_weights), ',', absl::SkipWhitespace());
  for (const std::string& text : weights) {
    double w = 0;
    if (!absl::SimpleAtod(text, &w)) {
      return Fail(
          absl::StrCat("--sweep_weights: '", text, "' is not a number"));
    }
    options.weights.push_back(w);
  }
  if (!absl::GetFlag(FLAGS_approaches).empty()) {
    options.approaches = experiment.approaches;
  }
  options.styles = experiment.styles;
  options.generation = experiment.generation;
  options.threads = experiment.threads;
  options.seconds = experiment.seconds;
  options.served = absl::GetFlag(FLAGS_sweep_served);
  options.served_cleanup = experiment.served_cleanup;
  options.progress = [](int done, int total) {
    if (done % 20 == 0 || done == total) {
      std::fprintf(stderr, "[%4d/%d] sweep clips\n", done, total);
    }
  };
  std::vector<WeightSweepClip> clips;
  auto points = RunWeightSweep(fcrbm, hfcrbm, judge, options, &clips);
  if (!points.ok()) return Fail(std::string(points.status().message()));
  std::string markdown = WeightSweepToMarkdown(*points);
  const std::string controller = StyleControllerToMarkdown(clips);
  if (!controller.empty()) absl::StrAppend(&markdown, "\n", controller);
  return PrintAndWriteMarkdown(markdown);
}

// --gibbs_sweep's counts, checked before a run of minutes.
absl::StatusOr<std::vector<int>> GibbsSweepCounts() {
  std::vector<int> counts;
  const std::vector<std::string> texts = absl::StrSplit(
      absl::GetFlag(FLAGS_gibbs_sweep), ',', absl::SkipWhitespace());
  for (const std::string& text : texts) {
    int count = 0;
    if (!absl::SimpleAtoi(text, &count) || count <= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("--gibbs_sweep: '", text, "' is not a count"));
    }
    counts.push_back(count);
  }
  return counts;
}

int RunGibbsSweepReport(std::shared_ptr<const StyleModel> fcrbm,
                        std::shared_ptr<const StyleModel> hfcrbm,
                        const Judge& judge, const ExperimentOptions& options,
                        const std::vector<int>& counts) {
  auto points = RunGibbsSweep(fcrbm, hfcrbm, judge, options, counts);
  if (!points.ok()) return Fail(std::string(points.status().message()));
  if (!absl::GetFlag(FLAGS_gibbs_sweep_plot).empty()) {
    if (absl::Status s =
            WriteGibbsSweepPlot(*points, absl::GetFlag(FLAGS_gibbs_sweep_plot));
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
  }
  return PrintAndWriteMarkdown(GibbsSweepToMarkdown(*points));
}

// The folders the outputs go to exist and are writable, checked before a
// run of minutes rather than after it.
absl::Status CheckOutputs() {
  auto check_dir = [](const std::string& flag, const std::string& dir) {
    if (dir.empty() || ::access(dir.c_str(), W_OK) == 0) {
      return absl::OkStatus();
    }
    return absl::ErrnoToStatus(
        errno, absl::StrCat("--", flag, "=", dir, ": cannot write there"));
  };
  auto dir_of = [](const std::string& file) -> std::string {
    if (file.empty()) return "";
    const size_t slash = file.find_last_of('/');
    return slash == std::string::npos ? "." : file.substr(0, slash + 1);
  };
  for (const auto& [flag, dir] :
       std::vector<std::pair<std::string, std::string>>{
           {"json_out", dir_of(absl::GetFlag(FLAGS_json_out))},
           {"markdown_out", dir_of(absl::GetFlag(FLAGS_markdown_out))},
           {"position_plot", dir_of(absl::GetFlag(FLAGS_position_plot))},
           {"weight_plot", dir_of(absl::GetFlag(FLAGS_weight_plot))},
           {"heatmap_dir", absl::GetFlag(FLAGS_heatmap_dir)},
           {"posterior_plot_dir", absl::GetFlag(FLAGS_posterior_plot_dir)}}) {
    if (absl::Status s = check_dir(flag, dir); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// The experiment's options from the flags (checked by Validate after).
absl::StatusOr<ExperimentOptions> ExperimentOptionsFromFlags() {
  ExperimentOptions options;
  const std::vector<std::string> styles =
      absl::StrSplit(absl::GetFlag(FLAGS_styles), ',', absl::SkipWhitespace());
  options.styles = styles;
  if (!absl::GetFlag(FLAGS_approaches).empty()) {
    options.approaches.clear();
    const std::vector<std::string> names = absl::StrSplit(
        absl::GetFlag(FLAGS_approaches), ',', absl::SkipWhitespace());
    for (const std::string& name : names) {
      const std::optional<Approach> a = StringToApproach(name);
      if (!a) {
        return absl::InvalidArgumentError(
            absl::StrCat("unknown approach '", name, "' in --approaches"));
      }
      options.approaches.push_back(*a);
    }
  }
  options.seeds = absl::GetFlag(FLAGS_seeds);
  options.seconds = absl::GetFlag(FLAGS_seconds);
  options.generation.gibbs_iterations = absl::GetFlag(FLAGS_gibbs_iterations);
  options.generation.mean_field = absl::GetFlag(FLAGS_mean_field);
  options.generation.seed_position = absl::GetFlag(FLAGS_seed_position);
  options.threads = absl::GetFlag(FLAGS_threads);
  options.one_hot = absl::GetFlag(FLAGS_one_hot);
  options.served = absl::GetFlag(FLAGS_served);
  options.served_cleanup.hold_planted_feet =
      absl::GetFlag(FLAGS_served_hold_planted_feet);
  options.served_cleanup.hold_heading =
      absl::GetFlag(FLAGS_served_hold_heading);
  options.served_cleanup.keep_model_speed =
      absl::GetFlag(FLAGS_served_keep_model_speed);
  options.served_cleanup.min_speed_fraction =
      absl::GetFlag(FLAGS_served_min_speed_fraction);
  options.served_cleanup.smooth_pose = absl::GetFlag(FLAGS_served_smooth_pose);
  return options;
}

// Runs the experiment with a progress line and writes every report asked for.
int RunAndReport(const std::shared_ptr<const StyleModel>& fcrbm,
                 const std::shared_ptr<const StyleModel>& hfcrbm,
                 const Judge& judge, ExperimentOptions options) {
  const auto start = std::chrono::steady_clock::now();
  int last_printed = -1;
  options.progress = [&](int done, int total, const std::string& what) {
    const int percent = 100 * done / total;
    if (percent == last_printed && done != total) return;
    last_printed = percent;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    std::fprintf(stderr, "[%4d/%d] %3d%%  %4.0f s, ~%4.0f s left  %s\n", done,
                 total, percent, elapsed, elapsed / done * (total - done),
                 what.c_str());
  };
  auto result = RunExperiment(fcrbm, hfcrbm, judge, options);
  if (!result.ok()) return Fail(std::string(result.status().message()));

  const std::string markdown =
      ExperimentToMarkdown(*result, judge,
                           absl::GetFlag(FLAGS_heatmap_dir).empty()
                               ? ""
                               : absl::GetFlag(FLAGS_markdown_image_dir));
  if (int code = PrintAndWriteMarkdown(markdown); code != 0) return code;
  if (!absl::GetFlag(FLAGS_json_out).empty()) {
    if (absl::Status s = WriteFileAtomically(absl::GetFlag(FLAGS_json_out),
                                             ExperimentToJson(*result, judge));
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
  }
  if (!absl::GetFlag(FLAGS_heatmap_dir).empty()) {
    if (absl::Status s =
            WriteHeatMaps(*result, absl::GetFlag(FLAGS_heatmap_dir));
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
  }
  if (!absl::GetFlag(FLAGS_position_plot).empty()) {
    if (absl::Status s =
            WritePositionPlot(*result, absl::GetFlag(FLAGS_position_plot));
        !s.ok()) {
      return Fail(std::string(s.message()));
    }
  }
  return 0;
}

int Main() {
  if (absl::Status s = CheckOutputs(); !s.ok()) {
    return Fail(std::string(s.message()));
  }
  absl::StatusOr<std::vector<int>> gibbs_counts = GibbsSweepCounts();
  if (!gibbs_counts.ok()) {
    return Fail(std::string(gibbs_counts.status().message()));
  }
  std::string data_dir = absl::GetFlag(FLAGS_data_dir);
  if (data_dir.empty() && std::getenv("STYLEMOTION_DATA_DIR") != nullptr) {
    data_dir = std::getenv("STYLEMOTION_DATA_DIR");
  }
  if (data_dir.empty())
    return Fail("--data_dir is required (or STYLEMOTION_DATA_DIR)");

  absl::StatusOr<ExperimentOptions> parsed = ExperimentOptionsFromFlags();
  if (!parsed.ok()) return Fail(std::string(parsed.status().message()));
  ExperimentOptions options = *std::move(parsed);
  if (absl::Status s = Validate(options); !s.ok())
    return Fail(std::string(s.message()));
  // The classifier needs at least one window in the judged motion.
  const double window_seconds = absl::GetFlag(FLAGS_classifier_window_seconds);
  if (!(window_seconds > 0 && window_seconds <= options.seconds)) {
    return Fail(absl::StrCat("--classifier_window_seconds = ", window_seconds,
                             "; must be in (0, --seconds = ", options.seconds,
                             "]"));
  }

  auto hfcrbm = ReadSharedModelFile(absl::GetFlag(FLAGS_hfcrbm));
  if (!hfcrbm.ok()) return Fail(std::string(hfcrbm.status().message()));
  auto fcrbm = ReadSharedModelFile(absl::GetFlag(FLAGS_fcrbm));
  if (!fcrbm.ok()) return Fail(std::string(fcrbm.status().message()));
  if ((*hfcrbm)->kind != ModelKind::kHfcrbm ||
      (*fcrbm)->kind != ModelKind::kFcrbm) {
    return Fail(absl::StrCat(
        "--hfcrbm is a ", ModelKindToString((*hfcrbm)->kind), " and --fcrbm a ",
        ModelKindToString((*fcrbm)->kind), " model; pass one of each"));
  }
  if ((*fcrbm)->style_names != (*hfcrbm)->style_names) {
    return Fail("the FCRBM and HFCRBM models have different styles");
  }

  auto clips = StyleClipsOfModel(**hfcrbm);
  if (!clips.ok()) return Fail(std::string(clips.status().message()));
  std::fprintf(stderr, "loading the %zu training clips from %s ...\n",
               clips->size(), data_dir.c_str());
  auto real = LoadRealClips(data_dir, *clips);
  if (!real.ok()) return Fail(std::string(real.status().message()));
  auto takes = LoadTakePair(data_dir);
  if (!takes.ok()) return Fail(std::string(takes.status().message()));
  StyleClassifierOptions classifier_options;
  classifier_options.window_seconds = window_seconds;
  auto judge =
      Judge::Create(*std::move(real), *std::move(takes), classifier_options);
  if (!judge.ok()) return Fail(std::string(judge.status().message()));
  std::fprintf(stderr,
               "style space (C4): %.1f%% of %d held-out windows right; "
               "issue-4 classifier (diagnostic): %.1f%% of %d\n",
               100 * (*judge)->style_space().held_out().accuracy,
               (*judge)->style_space().held_out().windows,
               100 * (*judge)->classifier().held_out().accuracy,
               (*judge)->classifier().held_out().windows);

  if (!absl::GetFlag(FLAGS_sweep_weights).empty()) {
    return RunSweep(*fcrbm, *hfcrbm, **judge, options);
  }
  if (!absl::GetFlag(FLAGS_gibbs_sweep).empty()) {
    return RunGibbsSweepReport(*fcrbm, *hfcrbm, **judge, options,
                               *gibbs_counts);
  }
  if (!absl::GetFlag(FLAGS_weight_plot).empty()) {
    return RunWeightPlot(*fcrbm, *hfcrbm, **judge, options);
  }
  if (!absl::GetFlag(FLAGS_posterior_pairs).empty()) {
    return RunPosteriorPairs(*fcrbm, *hfcrbm, **judge, options);
  }
  if (absl::GetFlag(FLAGS_bottom_reconstruction)) {
    auto rows = MeasureBottomReconstruction(**hfcrbm, **judge);
    if (!rows.ok()) return Fail(std::string(rows.status().message()));
    return PrintAndWriteMarkdown(ReconstructionToMarkdown(*rows));
  }

  return RunAndReport(*fcrbm, *hfcrbm, **judge, options);
}

}  // namespace
}  // namespace stylemotion::evaluation

int main(int argc, char** argv) {
  stylemotion::SetProgramUsage(
      "Runs the paper's interpolation experiment with the automatic judge.",
      __FILE__);
  stylemotion::ParseCommandLine(argc, argv);
  return stylemotion::evaluation::Main();
}
