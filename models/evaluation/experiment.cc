#include "models/evaluation/experiment.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "common/config_error.h"
#include "common/status_macros.h"
#include "models/evaluation/animation_blend.h"
#include "models/evaluation/motion_measures.h"
#include "models/evaluation/style_cues.h"
#include "models/generate/generator.h"
#include "models/motion/foot_contact.h"

namespace stylemotion::evaluation {
namespace {

absl::StatusOr<MatrixD> GenerateClip(std::shared_ptr<const StyleModel> model,
                                     InterpolationMode mode,
                                     const std::vector<float>& style,
                                     const std::string& seed_clip, int frames,
                                     const GenerationSettings& generation,
                                     uint64_t seed) {
  GeneratorOptions options;
  options.mode = mode;
  options.style = style;
  options.seed_clip = seed_clip;
  const SeedClip* clip = model->FindSeedClip(seed_clip);
  if (clip == nullptr) {
    return absl::NotFoundError(
        absl::StrCat("the model has no seed clip '", seed_clip, "'"));
  }
  const int latest_offset =
      std::max(0, static_cast<int>(clip->frames.rows()) - model->seed_frames());
  options.seed_offset =
      static_cast<int>(std::lround(generation.seed_position * latest_offset));
  options.gibbs_iterations = generation.gibbs_iterations;
  options.mean_field = generation.mean_field;
  options.rng_seed = seed;
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Create(std::move(model), options);
  if (!generator.ok()) return generator.status();
  MatrixD poses(frames, (*generator)->model().skeleton.pose_size());
  GeneratedFrame frame;
  for (int t = 0; t < frames; ++t) {
    (*generator)->Step(&frame);
    for (int c = 0; c < poses.cols(); ++c) poses(t, c) = frame.pose[c];
  }
  return poses;
}

}  // namespace

bool UsesHfcrbm(Approach a) {
  return a == Approach::kHfcrbmLabel || a == Approach::kHfcrbmMultiPath ||
         a == Approach::kHfcrbmLabelServed ||
         a == Approach::kHfcrbmMultiPathServed;
}

InterpolationMode ModeOf(Approach a) {
  return a == Approach::kFcrbmLabel || a == Approach::kHfcrbmLabel ||
                 a == Approach::kFcrbmLabelServed ||
                 a == Approach::kHfcrbmLabelServed
             ? InterpolationMode::kStyleLabel
             : InterpolationMode::kMultiPath;
}

absl::StatusOr<MatrixD> BlendClip(
    Approach approach, const RealClips& clips,
    const std::shared_ptr<const StyleModel>& fcrbm,
    const std::shared_ptr<const StyleModel>& hfcrbm, int a, int b,
    double weight_a, uint64_t seed, int frames,
    const GenerationSettings& generation) {
  if (approach == Approach::kAnimationBlend) {
    AnimationBlendOptions blend;
    blend.weight_a = weight_a;
    blend.frames = frames;
    blend.first_cycle = static_cast<int>(seed) - 1;
    return TimeWarpedBlend(clips.skeleton, clips.clips[a], clips.clips[b],
                           clips.fps, blend);
  }
  const std::shared_ptr<const StyleModel>& model =
      UsesHfcrbm(approach) ? hfcrbm : fcrbm;
  const std::string& name_a = clips.clips[a].style;
  std::vector<float> style(model->num_styles(), 0.0f);
  style[model->FindStyle(name_a)] += static_cast<float>(weight_a);
  style[model->FindStyle(clips.clips[b].style)] +=
      static_cast<float>(1 - weight_a);
  return GenerateClip(model, ModeOf(approach), style, name_a, frames,
                      generation, seed);
}

const char* ApproachToString(Approach approach) {
  switch (approach) {
    case Approach::kFcrbmLabel:
      return "fcrbm_label";
    case Approach::kFcrbmMultiPath:
      return "fcrbm_multipath";
    case Approach::kHfcrbmLabel:
      return "hfcrbm_label";
    case Approach::kHfcrbmMultiPath:
      return "hfcrbm_multipath";
    case Approach::kAnimationBlend:
      return "animation_blend";
    case Approach::kFcrbmLabelServed:
      return "fcrbm_label_served";
    case Approach::kFcrbmMultiPathServed:
      return "fcrbm_multipath_served";
    case Approach::kHfcrbmLabelServed:
      return "hfcrbm_label_served";
    case Approach::kHfcrbmMultiPathServed:
      return "hfcrbm_multipath_served";
  }
  return "?";
}

std::optional<Approach> StringToApproach(std::string_view name) {
  for (Approach a : kAllApproaches) {
    if (name == ApproachToString(a)) return a;
  }
  return std::nullopt;
}

const char* ApproachTitle(Approach approach) {
  switch (approach) {
    case Approach::kFcrbmLabel:
      return "FCRBM style-label";
    case Approach::kFcrbmMultiPath:
      return "FCRBM multi-path (visible layer)";
    case Approach::kHfcrbmLabel:
      return "HFCRBM style-label";
    case Approach::kHfcrbmMultiPath:
      return "HFCRBM multi-path (hidden layer)";
    case Approach::kAnimationBlend:
      return "Animation blending (time-warped linear)";
    case Approach::kFcrbmLabelServed:
      return "FCRBM style-label, served";
    case Approach::kFcrbmMultiPathServed:
      return "FCRBM multi-path, served";
    case Approach::kHfcrbmLabelServed:
      return "HFCRBM style-label, served";
    case Approach::kHfcrbmMultiPathServed:
      return "HFCRBM multi-path, served";
  }
  return "?";
}

double PaperSuccessPercent(Approach approach) {
  switch (approach) {
    case Approach::kFcrbmLabel:
      return 8.3;
    case Approach::kFcrbmMultiPath:
      return 32.8;
    case Approach::kHfcrbmLabel:
      return 36.7;
    case Approach::kHfcrbmMultiPath:
      return 55;
    case Approach::kAnimationBlend:
    case Approach::kFcrbmLabelServed:
    case Approach::kFcrbmMultiPathServed:
    case Approach::kHfcrbmLabelServed:
    case Approach::kHfcrbmMultiPathServed:
      return -1;
  }
  return -1;
}

bool IsServed(Approach approach) {
  return approach == Approach::kFcrbmLabelServed ||
         approach == Approach::kFcrbmMultiPathServed ||
         approach == Approach::kHfcrbmLabelServed ||
         approach == Approach::kHfcrbmMultiPathServed;
}

Approach ServedOf(Approach approach) {
  switch (approach) {
    case Approach::kFcrbmLabel:
      return Approach::kFcrbmLabelServed;
    case Approach::kFcrbmMultiPath:
      return Approach::kFcrbmMultiPathServed;
    case Approach::kHfcrbmLabel:
      return Approach::kHfcrbmLabelServed;
    case Approach::kHfcrbmMultiPath:
      return Approach::kHfcrbmMultiPathServed;
    default:
      return approach;
  }
}

absl::Status Validate(const GenerationSettings& g) {
  if (g.gibbs_iterations < 0) {
    return ConfigurationError("GenerationSettings::gibbs_iterations",
                              absl::StrCat(g.gibbs_iterations),
                              ">= 0 (0: the model's default)");
  }
  if (!(g.seed_position >= 0 && g.seed_position <= 1)) {
    return ConfigurationError("GenerationSettings::seed_position",
                              absl::StrCat(g.seed_position), "in [0, 1]");
  }
  return absl::OkStatus();
}

absl::Status Validate(const ExperimentOptions& o) {
  auto invalid = [](const std::string& field, const std::string& value,
                    const std::string& rule) {
    return ConfigurationError(absl::StrCat("ExperimentOptions::", field), value,
                              rule);
  };
  if (o.seeds < 1) return invalid("seeds", absl::StrCat(o.seeds), ">= 1");
  if (!(o.seconds >= 2 && o.seconds <= 600)) {
    return invalid("seconds", absl::StrCat(o.seconds), "in [2, 600]");
  }
  if (absl::Status s = Validate(o.generation); !s.ok()) return s;
  if (absl::Status s = Validate(o.served_cleanup); !s.ok()) return s;
  if (o.threads < 1 || o.threads > 64) {
    return invalid("threads", absl::StrCat(o.threads), "in [1, 64]");
  }
  if (o.approaches.empty()) return invalid("approaches", "{}", "not empty");
  for (Approach a : o.approaches) {
    if (IsServed(a)) {
      return invalid("approaches", ApproachToString(a),
                     "no served rows (they follow from `served`)");
    }
  }
  const std::set<std::string> distinct(o.styles.begin(), o.styles.end());
  if ((!o.styles.empty() && o.styles.size() < 2) ||
      distinct.size() != o.styles.size()) {
    return invalid("styles", absl::StrJoin(o.styles, ","),
                   "empty (all) or at least 2 different styles");
  }
  return absl::OkStatus();
}

double SteadyHeadingDrift(const RealClip& clip, double fps) {
  double sum = 0, weight = 0;
  for (const FrameRange& r : clip.steady) {
    const int length = r.end - r.begin;
    if (length < 2 * fps) continue;
    sum += length * HeadingDrift(clip.poses().middleRows(r.begin, length), fps);
    weight += length;
  }
  return weight > 0 ? sum / weight : 0;
}

namespace {

using StyleModelPtr = std::shared_ptr<const StyleModel>;

// The styles to blend, as indices into the judge's clips.
absl::Status ResolveStyles(const RealClips& clips,
                           const ExperimentOptions& options,
                           ExperimentResult* result) {
  result->styles =
      options.styles.empty() ? clips.style_names() : options.styles;
  for (const std::string& style : result->styles) {
    const int index = clips.Find(style);
    if (index < 0) {
      return absl::NotFoundError(absl::StrCat(
          "style '", style, "' has no training clip in the judge"));
    }
    result->style_indices.push_back(index);
  }
  return absl::OkStatus();
}

// Every model an approach needs is given, has the styles and runs at the
// judge's rate.
absl::Status CheckModels(const StyleModelPtr& fcrbm,
                         const StyleModelPtr& hfcrbm, const RealClips& clips,
                         const ExperimentOptions& options,
                         const std::vector<std::string>& styles) {
  bool needs_fcrbm = false, needs_hfcrbm = false;
  for (Approach a : options.approaches) {
    if (a == Approach::kAnimationBlend) continue;
    (UsesHfcrbm(a) ? needs_hfcrbm : needs_fcrbm) = true;
  }
  for (const auto& [model, needed, name] :
       {std::make_tuple(fcrbm, needs_fcrbm, "FCRBM"),
        std::make_tuple(hfcrbm, needs_hfcrbm, "HFCRBM")}) {
    if (!needed) continue;
    if (model == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("no ", name, " model given"));
    }
    for (const std::string& style : styles) {
      if (model->FindStyle(style) < 0 ||
          model->FindSeedClip(style) == nullptr) {
        return absl::NotFoundError(absl::StrCat(
            "the ", name, " model has no style or seed clip '", style, "'"));
      }
    }
    if (std::abs(model->fps - clips.fps) > 1e-9) {
      return absl::InvalidArgumentError(
          absl::StrCat("the ", name, " model runs at ", model->fps,
                       " fps; the judge at ", clips.fps));
    }
  }
  return absl::OkStatus();
}

// The runs' served copies and the calibrations they are cleaned with.
struct ServedPlan {
  std::vector<int> served_index;  // run k's served copy, or -1
  std::map<const StyleModel*, FootContactCalibration> calibrations;
};

// Jobs: blends first, then one-hot runs; with options.served, a served copy
// of every model run after them.
absl::StatusOr<ServedPlan> PlanRuns(const StyleModelPtr& fcrbm,
                                    const StyleModelPtr& hfcrbm,
                                    const ExperimentOptions& options,
                                    ExperimentResult* result) {
  ExperimentResult& r = *result;
  const int n = static_cast<int>(r.styles.size());
  for (Approach approach : options.approaches) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const bool one_hot = i == j;
        if (one_hot &&
            (!options.one_hot || approach == Approach::kAnimationBlend)) {
          continue;
        }
        for (int s = 1; s <= options.seeds; ++s) {
          ExperimentRun run;
          run.approach = approach;
          run.a = r.style_indices[i];
          run.b = r.style_indices[j];
          run.seed = static_cast<uint64_t>(s);
          r.runs.push_back(run);
        }
      }
    }
  }
  std::stable_partition(r.runs.begin(), r.runs.end(),
                        [](const ExperimentRun& r) { return !r.one_hot(); });

  // Served rows: a copy of every model run, judged after foot-contact cleanup
  // of the same clip. served_index[k] is run k's served copy, or -1.
  const int total = static_cast<int>(r.runs.size());
  ServedPlan plan;
  plan.served_index.assign(total, -1);
  if (options.served) {
    for (int k = 0; k < total; ++k) {
      if (r.runs[k].approach == Approach::kAnimationBlend) continue;
      ExperimentRun served = r.runs[k];
      served.approach = ServedOf(served.approach);
      plan.served_index[k] = static_cast<int>(r.runs.size());
      r.runs.push_back(served);
    }
    for (const std::shared_ptr<const StyleModel>& model : {fcrbm, hfcrbm}) {
      if (model == nullptr) continue;
      absl::StatusOr<FootContactCalibration> calibration =
          CalibrateFootContact(*model, options.served_cleanup);
      if (!calibration.ok()) return calibration.status();
      plan.calibrations[model.get()] = *calibration;
    }
  }

  return plan;
}

// Generates and judges every run on options.threads threads.
absl::Status RunJobs(const StyleModelPtr& fcrbm, const StyleModelPtr& hfcrbm,
                     const Judge& judge, const ExperimentOptions& options,
                     const ServedPlan& plan, ExperimentResult* result_out) {
  ExperimentResult& result = *result_out;
  const RealClips& clips = judge.clips();
  const int total = static_cast<int>(plan.served_index.size());
  const int frames = static_cast<int>(std::lround(options.seconds * clips.fps));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  int done = 0;
  absl::Status error;
  const auto start_time = std::chrono::steady_clock::now();
  auto worker = [&]() {
    while (!failed.load()) {
      const int index = next.fetch_add(1);
      if (index >= total) return;
      ExperimentRun& run = result.runs[index];
      const std::string& name_a = clips.clips[run.a].style;
      const std::string& name_b = clips.clips[run.b].style;
      const absl::StatusOr<MatrixD> poses =
          BlendClip(run.approach, clips, fcrbm, hfcrbm, run.a, run.b,
                    /*weight_a=*/0.5, run.seed, frames, options.generation);
      if (!poses.ok()) {
        std::lock_guard<std::mutex> lock(mutex);
        if (error.ok()) error = poses.status();
        failed = true;
        return;
      }
      run.verdict = judge.Evaluate(*poses, run.a, run.b);
      if (plan.served_index[index] >= 0) {
        const StyleModel& model = UsesHfcrbm(run.approach) ? *hfcrbm : *fcrbm;
        result.runs[plan.served_index[index]].verdict = judge.Evaluate(
            CleanFootContact(model.skeleton, plan.calibrations.at(&model),
                             *poses, options.served_cleanup),
            run.a, run.b);
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (options.progress) {
        options.progress(
            done, total,
            absl::StrFormat(
                "%s %s%s seed %d: %s", ApproachTitle(run.approach), name_a,
                run.one_hot() ? "" : " x " + name_b, run.seed,
                run.verdict.success() ? "pass" : run.verdict.FailureSummary()));
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < options.threads; ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  result.wall_seconds = std::chrono::duration<double>(
                            std::chrono::steady_clock::now() - start_time)
                            .count();

  return error;
}

// One approach's pass rates, grid and measures over its runs.
ApproachSummary Summarise(Approach approach, const ExperimentResult& result,
                          const std::vector<int>& position, int seeds) {
  const int n = static_cast<int>(result.styles.size());
  ApproachSummary s;
  s.approach = approach;
  s.grid = Eigen::MatrixXi::Constant(n, n, -1);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j) s.grid(i, j) = 0;
    }
  }
  std::vector<int> seed_runs(seeds, 0), seed_successes(seeds, 0);
  std::map<std::string, int> check_passes, check_counts;
  int c1 = 0, c2 = 0, c3 = 0, c4 = 0, c5 = 0, c4_v1 = 0;
  std::vector<double> drift, skating, skating_ratio, speed_ratio, jitter_ratio;
  for (const ExperimentRun& run : result.runs) {
    if (run.approach != approach) continue;
    const Verdict& v = run.verdict;
    const int i = position[run.a], j = position[run.b];
    if (run.one_hot()) {
      ++s.one_hot_runs;
      s.one_hot_successes += v.success();
      if (s.grid(i, i) < 0) s.grid(i, i) = 0;
      s.grid(i, i) += v.success();
      continue;
    }
    ++s.blend_runs;
    s.blend_successes += v.success();
    s.grid(i, j) += v.success();
    ++seed_runs[run.seed - 1];
    seed_successes[run.seed - 1] += v.success();
    c1 += v.c1;
    c2 += v.c2;
    c3 += v.c3;
    c4 += v.c4;
    c5 += v.c5;
    c4_v1 += v.c4_v1;
    int failed_checks = 0;
    const Check* failed = nullptr;
    for (const Check& c : v.checks) {
      ++check_counts[c.name];
      check_passes[c.name] += c.pass;
      if (!c.pass) {
        ++failed_checks;
        failed = &c;
      }
    }
    if (failed_checks == 1) ++s.sole_failures[failed->name];
    drift.push_back(v.measurement.motion.heading_drift);
    skating.push_back(v.measurement.motion.foot_skating);
    skating_ratio.push_back(v.skating_ratio);
    speed_ratio.push_back(v.net_speed_ratio);
    jitter_ratio.push_back(v.jitter_ratio);
  }
  const double runs = std::max(1, s.blend_runs);
  s.success_rate = s.blend_successes / runs;
  s.c1_rate = c1 / runs;
  s.c2_rate = c2 / runs;
  s.c3_rate = c3 / runs;
  s.c4_rate = c4 / runs;
  s.c5_rate = c5 / runs;
  s.c4_v1_rate = c4_v1 / runs;
  for (int k = 0; k < seeds; ++k) {
    s.seed_success_rates.push_back(
        seed_runs[k] > 0 ? static_cast<double>(seed_successes[k]) / seed_runs[k]
                         : 0);
  }
  for (const auto& [name, count] : check_counts) {
    s.check_pass_rates[name] = static_cast<double>(check_passes[name]) / count;
  }
  auto max_of = [](const std::vector<double>& x) {
    return x.empty() ? 0.0 : *std::max_element(x.begin(), x.end());
  };
  s.median_heading_drift = Median(drift);
  s.max_heading_drift = max_of(drift);
  s.median_foot_skating = Median(skating);
  s.median_skating_ratio = Median(skating_ratio);
  s.median_net_speed_ratio = Median(speed_ratio);
  s.min_net_speed_ratio =
      speed_ratio.empty()
          ? 0.0
          : *std::min_element(speed_ratio.begin(), speed_ratio.end());
  s.median_jitter_ratio = Median(jitter_ratio);
  s.max_jitter_ratio = max_of(jitter_ratio);
  return s;
}

// The real clips' skating and drift, beside the approaches'.
void SummariseReal(const Judge& judge, ExperimentResult* result) {
  const RealClips& clips = judge.clips();
  std::vector<double> real_skating, real_drift, real_skating_ratio;
  for (int s = 0; s < clips.num_styles(); ++s) {
    const StyleReference& ref = judge.reference(s);
    real_skating.push_back(ref.foot_skating);
    real_skating_ratio.push_back(ref.foot_skating / ref.mean_speed);
    real_drift.push_back(SteadyHeadingDrift(clips.clips[s], clips.fps));
  }
  result->real_median_foot_skating = Median(real_skating);
  result->real_median_heading_drift = Median(real_drift);
  result->real_max_heading_drift =
      *std::max_element(real_drift.begin(), real_drift.end());
  result->real_median_skating_ratio = Median(real_skating_ratio);
}

}  // namespace

absl::StatusOr<ExperimentResult> RunExperiment(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    const ExperimentOptions& options) {
  RETURN_IF_ERROR(Validate(options));
  const RealClips& clips = judge.clips();
  ExperimentResult result;
  result.seeds = options.seeds;
  result.seconds = options.seconds;
  RETURN_IF_ERROR(ResolveStyles(clips, options, &result));
  RETURN_IF_ERROR(CheckModels(fcrbm, hfcrbm, clips, options, result.styles));
  result.generation = options.generation;
  result.fcrbm_gibbs = fcrbm == nullptr ? 0
                       : options.generation.gibbs_iterations > 0
                           ? options.generation.gibbs_iterations
                           : fcrbm->defaults.gibbs_iterations.value();
  result.hfcrbm_gibbs = hfcrbm == nullptr ? 0
                        : options.generation.gibbs_iterations > 0
                            ? options.generation.gibbs_iterations
                            : hfcrbm->defaults.gibbs_iterations.value();

  absl::StatusOr<ServedPlan> plan = PlanRuns(fcrbm, hfcrbm, options, &result);
  if (!plan.ok()) return plan.status();
  RETURN_IF_ERROR(RunJobs(fcrbm, hfcrbm, judge, options, *plan, &result));

  // Summaries.
  const int n = static_cast<int>(result.styles.size());
  std::vector<int> position(clips.num_styles(), -1);
  for (int i = 0; i < n; ++i) position[result.style_indices[i]] = i;
  std::vector<Approach> reported = options.approaches;
  if (options.served) {
    for (Approach approach : options.approaches) {
      if (approach != Approach::kAnimationBlend) {
        reported.push_back(ServedOf(approach));
      }
    }
  }
  for (Approach approach : reported)
    result.summaries.push_back(
        Summarise(approach, result, position, options.seeds));
  SummariseReal(judge, &result);
  return result;
}

}  // namespace stylemotion::evaluation
