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
#include "models/base/config_error.h"
#include "models/evaluation/animation_blend.h"
#include "models/evaluation/motion_measures.h"
#include "models/evaluation/style_cues.h"
#include "models/foot_contact.h"
#include "models/generator.h"
#include "nlohmann/json.hpp"

namespace stylemotion::evaluation {
namespace {

using Json = nlohmann::ordered_json;

// Six significant digits, as the markdown tables; NaN and infinities become
// null (nlohmann writes non-finite numbers as null).
double JsonNumber(double x) {
  if (!std::isfinite(x)) return x;
  return std::strtod(absl::StrFormat("%.6g", x).c_str(), nullptr);
}

// Compact, with any invalid UTF-8 replaced rather than thrown on.
std::string Dump(const Json& j) {
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

Json CuesJson(const CueValues& cues) {
  Json out = Json::object();
  for (int k = 0; k < kNumCues; ++k) out[CueName(k)] = JsonNumber(cues[k]);
  return out;
}

std::string Percent(double fraction) {
  return absl::StrFormat("%.1f%%", 100 * fraction);
}

absl::StatusOr<MatrixD> GenerateClip(std::shared_ptr<const StyleModel> model,
                                     InterpolationMode mode,
                                     const std::vector<float>& style,
                                     const std::string& seed_clip,
                                     int frames,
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
    Approach approach,
    const RealClips& clips,
    const std::shared_ptr<const StyleModel>& fcrbm,
    const std::shared_ptr<const StyleModel>& hfcrbm,
    int a,
    int b,
    double weight_a,
    uint64_t seed,
    int frames,
    const GenerationSettings& generation) {
  if (approach == Approach::kAnimationBlend) {
    AnimationBlendOptions blend;
    blend.weight_a = weight_a;
    blend.frames = frames;
    blend.first_cycle = static_cast<int>(seed) - 1;
    return TimeWarpedBlend(
        clips.skeleton, clips.clips[a], clips.clips[b], clips.fps, blend);
  }
  const std::shared_ptr<const StyleModel>& model =
      UsesHfcrbm(approach) ? hfcrbm : fcrbm;
  const std::string& name_a = clips.clips[a].style;
  std::vector<float> style(model->num_styles(), 0.0f);
  style[model->FindStyle(name_a)] += static_cast<float>(weight_a);
  style[model->FindStyle(clips.clips[b].style)] +=
      static_cast<float>(1 - weight_a);
  return GenerateClip(
      model, ModeOf(approach), style, name_a, frames, generation, seed);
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
    return absl::InvalidArgumentError(
        absl::StrCat("gibbs_iterations = ",
                     g.gibbs_iterations,
                     "; must be >= 0 (0: the model's default)"));
  }
  if (!(g.seed_position >= 0 && g.seed_position <= 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "seed_position = ", g.seed_position, "; must be in [0, 1]"));
  }
  return absl::OkStatus();
}

absl::Status Validate(const ExperimentOptions& o) {
  auto invalid = [](const std::string& field,
                    const std::string& value,
                    const std::string& rule) {
    return ConfigurationError(
        absl::StrCat("ExperimentOptions::", field), value, rule);
  };
  if (o.seeds < 1) return invalid("seeds", absl::StrCat(o.seeds), "seeds >= 1");
  if (!(o.seconds >= 2 && o.seconds <= 600)) {
    return invalid("seconds", absl::StrCat(o.seconds), "2 <= seconds <= 600");
  }
  if (absl::Status s = Validate(o.generation); !s.ok()) return s;
  if (absl::Status s = Validate(o.served_cleanup); !s.ok()) return s;
  if (o.threads < 1 || o.threads > 64) {
    return invalid("threads", absl::StrCat(o.threads), "1 <= threads <= 64");
  }
  if (o.approaches.empty()) return invalid("approaches", "{}", "not empty");
  for (Approach a : o.approaches) {
    if (IsServed(a)) {
      return invalid("approaches",
                     ApproachToString(a),
                     "no served rows (they follow from `served`)");
    }
  }
  const std::set<std::string> distinct(o.styles.begin(), o.styles.end());
  if ((!o.styles.empty() && o.styles.size() < 2) ||
      distinct.size() != o.styles.size()) {
    return invalid("styles",
                   absl::StrJoin(o.styles, ","),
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

absl::StatusOr<ExperimentResult> RunExperiment(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm,
    const Judge& judge,
    const ExperimentOptions& options) {
  if (absl::Status s = Validate(options); !s.ok()) return s;
  const RealClips& clips = judge.clips();
  ExperimentResult result;
  result.seeds = options.seeds;
  result.seconds = options.seconds;
  result.styles = options.styles.empty() ? clips.style_names() : options.styles;
  for (const std::string& style : result.styles) {
    const int index = clips.Find(style);
    if (index < 0) {
      return absl::NotFoundError(absl::StrCat(
          "style '", style, "' has no training clip in the judge"));
    }
    result.style_indices.push_back(index);
  }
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
    for (const std::string& style : result.styles) {
      if (model->FindStyle(style) < 0 ||
          model->FindSeedClip(style) == nullptr) {
        return absl::NotFoundError(absl::StrCat(
            "the ", name, " model has no style or seed clip '", style, "'"));
      }
    }
    if (std::abs(model->fps - clips.fps) > 1e-9) {
      return absl::InvalidArgumentError(absl::StrCat("the ",
                                                     name,
                                                     " model runs at ",
                                                     model->fps,
                                                     " fps; the judge at ",
                                                     clips.fps));
    }
  }
  result.generation = options.generation;
  result.fcrbm_gibbs = fcrbm == nullptr ? 0
                       : options.generation.gibbs_iterations > 0
                           ? options.generation.gibbs_iterations
                           : fcrbm->defaults.gibbs_iterations;
  result.hfcrbm_gibbs = hfcrbm == nullptr ? 0
                        : options.generation.gibbs_iterations > 0
                            ? options.generation.gibbs_iterations
                            : hfcrbm->defaults.gibbs_iterations;

  // Jobs: blends first, then one-hot runs.
  const int n = static_cast<int>(result.styles.size());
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
          run.a = result.style_indices[i];
          run.b = result.style_indices[j];
          run.seed = static_cast<uint64_t>(s);
          result.runs.push_back(run);
        }
      }
    }
  }
  std::stable_partition(result.runs.begin(),
                        result.runs.end(),
                        [](const ExperimentRun& r) { return !r.one_hot(); });

  // Served rows: a copy of every model run, judged after foot-contact cleanup
  // of the same clip. served_index[k] is run k's served copy, or -1.
  const int total = static_cast<int>(result.runs.size());
  std::vector<int> served_index(total, -1);
  std::map<const StyleModel*, FootContactCalibration> calibrations;
  if (options.served) {
    for (int k = 0; k < total; ++k) {
      if (result.runs[k].approach == Approach::kAnimationBlend) continue;
      ExperimentRun served = result.runs[k];
      served.approach = ServedOf(served.approach);
      served_index[k] = static_cast<int>(result.runs.size());
      result.runs.push_back(served);
    }
    for (const std::shared_ptr<const StyleModel>& model : {fcrbm, hfcrbm}) {
      if (model == nullptr) continue;
      absl::StatusOr<FootContactCalibration> calibration =
          CalibrateFootContact(*model, options.served_cleanup);
      if (!calibration.ok()) return calibration.status();
      calibrations[model.get()] = *calibration;
    }
  }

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
      const absl::StatusOr<MatrixD> poses = BlendClip(run.approach,
                                                      clips,
                                                      fcrbm,
                                                      hfcrbm,
                                                      run.a,
                                                      run.b,
                                                      /*weight_a=*/0.5,
                                                      run.seed,
                                                      frames,
                                                      options.generation);
      if (!poses.ok()) {
        std::lock_guard<std::mutex> lock(mutex);
        if (error.ok()) error = poses.status();
        failed = true;
        return;
      }
      run.verdict = judge.Evaluate(*poses, run.a, run.b);
      if (served_index[index] >= 0) {
        const StyleModel& model = UsesHfcrbm(run.approach) ? *hfcrbm : *fcrbm;
        result.runs[served_index[index]].verdict =
            judge.Evaluate(CleanFootContact(model.skeleton,
                                            calibrations.at(&model),
                                            *poses,
                                            options.served_cleanup),
                           run.a,
                           run.b);
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (options.progress) {
        options.progress(
            done,
            total,
            absl::StrFormat(
                "%s %s%s seed %d: %s",
                ApproachTitle(run.approach),
                name_a,
                run.one_hot() ? "" : " x " + name_b,
                run.seed,
                run.verdict.success() ? "pass" : run.verdict.FailureSummary()));
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < options.threads; ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  if (!error.ok()) return error;
  result.wall_seconds = std::chrono::duration<double>(
                            std::chrono::steady_clock::now() - start_time)
                            .count();

  // Summaries.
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
  for (Approach approach : reported) {
    ApproachSummary s;
    s.approach = approach;
    s.grid = Eigen::MatrixXi::Constant(n, n, -1);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        if (i != j) s.grid(i, j) = 0;
      }
    }
    std::vector<int> seed_runs(options.seeds, 0),
        seed_successes(options.seeds, 0);
    std::map<std::string, int> check_passes, check_counts;
    int c1 = 0, c2 = 0, c3 = 0, c4 = 0, c5 = 0, c4_v1 = 0;
    std::vector<double> drift, skating, skating_ratio, speed_ratio,
        jitter_ratio;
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
    for (int k = 0; k < options.seeds; ++k) {
      s.seed_success_rates.push_back(
          seed_runs[k] > 0
              ? static_cast<double>(seed_successes[k]) / seed_runs[k]
              : 0);
    }
    for (const auto& [name, count] : check_counts) {
      s.check_pass_rates[name] =
          static_cast<double>(check_passes[name]) / count;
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
    result.summaries.push_back(std::move(s));
  }
  std::vector<double> real_skating, real_drift, real_skating_ratio;
  for (int s = 0; s < clips.num_styles(); ++s) {
    const StyleReference& ref = judge.reference(s);
    real_skating.push_back(ref.foot_skating);
    real_skating_ratio.push_back(ref.foot_skating / ref.mean_speed);
    real_drift.push_back(SteadyHeadingDrift(clips.clips[s], clips.fps));
  }
  result.real_median_foot_skating = Median(real_skating);
  result.real_median_heading_drift = Median(real_drift);
  result.real_max_heading_drift =
      *std::max_element(real_drift.begin(), real_drift.end());
  result.real_median_skating_ratio = Median(real_skating_ratio);
  return result;
}

std::string ExperimentToJson(const ExperimentResult& r, const Judge& judge) {
  const RealClips& clips = judge.clips();
  Json out;
  out["styles"] = r.styles;
  out["seeds"] = r.seeds;
  out["seconds"] = JsonNumber(r.seconds);
  out["fps"] = JsonNumber(clips.fps);
  out["gibbs_iterations"] = {{"fcrbm", r.fcrbm_gibbs},
                             {"hfcrbm", r.hfcrbm_gibbs}};
  out["mean_field"] = r.generation.mean_field;
  out["seed_position"] = JsonNumber(r.generation.seed_position);
  out["wall_seconds"] = JsonNumber(r.wall_seconds);
  const HeldOutEvaluation& h = judge.classifier().held_out();
  out["classifier"] = {
      {"held_out_accuracy", JsonNumber(h.accuracy)},
      {"held_out_windows", h.windows},
      {"shrinkage", JsonNumber(judge.classifier().shrinkage())}};
  const HeldOutEvaluation& hs = judge.style_space().held_out();
  out["style_space"] = {
      {"held_out_accuracy", JsonNumber(hs.accuracy)},
      {"held_out_windows", hs.windows},
      {"shrinkage", JsonNumber(judge.style_space().shrinkage())}};
  Json& tolerances = out["cue_tolerances"] = Json::object();
  for (int k = 0; k < kNumCues; ++k) {
    tolerances[CueName(k)] = JsonNumber(judge.cue_tolerances()[k]);
  }
  Json& references = out["references"] = Json::object();
  for (int s = 0; s < clips.num_styles(); ++s) {
    const StyleReference& ref = judge.reference(s);
    references[clips.clips[s].style] = {
        {"trial", clips.clips[s].trial},
        {"windows", ref.windows},
        {"contact_fraction", JsonNumber(ref.contact_fraction)},
        {"longest_flight_seconds", JsonNumber(ref.longest_flight_seconds)},
        {"foot_skating", JsonNumber(ref.foot_skating)},
        {"gait_peak", JsonNumber(ref.gait_peak)},
        {"gait_period", JsonNumber(ref.gait_period)},
        {"mean_speed", JsonNumber(ref.mean_speed)},
        {"leg_std", JsonNumber(ref.leg_std)},
        {"joint_jerk", JsonNumber(ref.joint_jerk)},
        {"net_speed", JsonNumber(ref.net_speed)},
        {"jitter", JsonNumber(ref.jitter)},
        {"cues", CuesJson(ref.cues)},
        {"steady_heading_drift",
         JsonNumber(SteadyHeadingDrift(clips.clips[s], clips.fps))}};
  }
  out["real_median_foot_skating"] = JsonNumber(r.real_median_foot_skating);
  out["real_median_heading_drift"] = JsonNumber(r.real_median_heading_drift);

  Json& approaches = out["approaches"] = Json::array();
  for (const ApproachSummary& s : r.summaries) {
    Json seeds = Json::array(), checks = Json::object(), sole = Json::object(),
         grid = Json::array();
    for (double x : s.seed_success_rates) seeds.push_back(JsonNumber(x));
    for (const auto& [name, rate] : s.check_pass_rates) {
      checks[name] = JsonNumber(rate);
    }
    for (const auto& [name, count] : s.sole_failures) sole[name] = count;
    for (int i = 0; i < s.grid.rows(); ++i) {
      Json row = Json::array();
      for (int j = 0; j < s.grid.cols(); ++j) {
        // Negative cells had no runs (the reference row's diagonal).
        row.push_back(s.grid(i, j) < 0 ? Json() : Json(s.grid(i, j)));
      }
      grid.push_back(std::move(row));
    }
    const double paper = PaperSuccessPercent(s.approach);
    approaches.push_back(
        {{"approach", ApproachToString(s.approach)},
         {"title", ApproachTitle(s.approach)},
         {"paper_percent", paper < 0 ? Json() : Json(JsonNumber(paper))},
         {"blend_runs", s.blend_runs},
         {"blend_successes", s.blend_successes},
         {"success_rate", JsonNumber(s.success_rate)},
         {"seed_success_rates", std::move(seeds)},
         {"c1", JsonNumber(s.c1_rate)},
         {"c2", JsonNumber(s.c2_rate)},
         {"c3", JsonNumber(s.c3_rate)},
         {"c4", JsonNumber(s.c4_rate)},
         {"c5", JsonNumber(s.c5_rate)},
         {"c4_v1", JsonNumber(s.c4_v1_rate)},
         {"checks", std::move(checks)},
         {"sole_failures", std::move(sole)},
         {"one_hot_runs", s.one_hot_runs},
         {"one_hot_successes", s.one_hot_successes},
         {"median_heading_drift", JsonNumber(s.median_heading_drift)},
         {"max_heading_drift", JsonNumber(s.max_heading_drift)},
         {"median_foot_skating", JsonNumber(s.median_foot_skating)},
         {"median_skating_ratio", JsonNumber(s.median_skating_ratio)},
         {"median_net_speed_ratio", JsonNumber(s.median_net_speed_ratio)},
         {"min_net_speed_ratio", JsonNumber(s.min_net_speed_ratio)},
         {"median_jitter_ratio", JsonNumber(s.median_jitter_ratio)},
         {"max_jitter_ratio", JsonNumber(s.max_jitter_ratio)},
         {"grid", std::move(grid)}});
  }

  Json& runs = out["runs"] = Json::array();
  for (const ExperimentRun& run : r.runs) {
    const Verdict& v = run.verdict;
    const MotionMeasures& m = v.measurement.motion;
    Json probabilities = Json::array();
    for (double x : v.measurement.style_probabilities) {
      probabilities.push_back(JsonNumber(x));
    }
    runs.push_back(
        {{"approach", ApproachToString(run.approach)},
         {"a", clips.clips[run.a].style},
         {"b", clips.clips[run.b].style},
         {"seed", run.seed},
         {"success", v.success()},
         {"c1", v.c1},
         {"c2", v.c2},
         {"c3", v.c3},
         {"c4", v.c4},
         {"c5", v.c5},
         {"c4_v1", v.c4_v1},
         {"failures", v.FailureSummary()},
         {"range_violation_fraction",
          JsonNumber(v.measurement.range_violation_fraction)},
         {"contact_fraction", JsonNumber(m.contact_fraction)},
         {"longest_flight_seconds", JsonNumber(m.longest_flight_seconds)},
         {"above_sinking_fraction", JsonNumber(m.above_sinking_fraction)},
         {"root_height",
          {JsonNumber(m.root_height_min), JsonNumber(m.root_height_max)}},
         {"foot_skating", JsonNumber(m.foot_skating)},
         {"gait_peak", JsonNumber(m.gait_peak)},
         {"gait_period", JsonNumber(m.gait_period)},
         {"mean_speed", JsonNumber(m.mean_speed)},
         {"leg_std", JsonNumber(m.leg_std)},
         {"joint_jerk", JsonNumber(m.joint_jerk)},
         {"heading_drift", JsonNumber(m.heading_drift)},
         {"net_speed", JsonNumber(m.net_speed.speed)},
         {"net_speed_ratio", JsonNumber(v.net_speed_ratio)},
         {"jitter_ratio", JsonNumber(v.jitter_ratio)},
         {"skating_ratio", JsonNumber(v.skating_ratio)},
         {"style_position",
          run.one_hot() || v.measurement.moving_windows == 0
              ? Json()
              : Json(JsonNumber(v.position.t))},
         {"cues", CuesJson(v.measurement.cues)},
         {"style_probabilities", std::move(probabilities)}});
  }
  // One run (summary, reference) per line keeps the committed file readable
  // and its diffs small.
  std::string text = "{\n";
  for (auto it = out.begin(); it != out.end(); ++it) {
    absl::StrAppend(&text, "  ", Dump(Json(it.key())), ": ");
    const Json& value = it.value();
    if (it.key() == "runs" || it.key() == "approaches") {
      text += "[\n";
      for (size_t k = 0; k < value.size(); ++k) {
        absl::StrAppend(
            &text, "    ", Dump(value[k]), k + 1 < value.size() ? ",\n" : "\n");
      }
      text += "  ]";
    } else if (it.key() == "references") {
      text += "{\n";
      for (auto ref = value.begin(); ref != value.end(); ++ref) {
        absl::StrAppend(&text,
                        "    ",
                        Dump(Json(ref.key())),
                        ": ",
                        Dump(ref.value()),
                        std::next(ref) != value.end() ? ",\n" : "\n");
      }
      text += "  }";
    } else {
      text += Dump(value);
    }
    text += std::next(it) != out.end() ? ",\n" : "\n";
  }
  return text + "}\n";
}

std::string ExperimentToMarkdown(const ExperimentResult& r,
                                 const Judge& judge,
                                 const std::string& image_dir) {
  std::string out;
  const int n = static_cast<int>(r.styles.size());
  absl::StrAppendFormat(
      &out,
      "%d styles (%s), %d ordered blends x %d seed(s) per approach, %.0f s "
      "judged "
      "after the seed at %.0f fps; Gibbs iterations: FCRBM %d, HFCRBM %d. "
      "Wall time %.0f s.\n\n",
      n,
      absl::StrJoin(r.styles, ", "),
      n * (n - 1),
      r.seeds,
      r.seconds,
      judge.clips().fps,
      r.fcrbm_gibbs,
      r.hfcrbm_gibbs,
      r.wall_seconds);
  if (r.generation.mean_field || r.generation.seed_position != 0) {
    absl::StrAppendFormat(&out,
                          "Generation: %s chains, seed window at position %g "
                          "of the seed clip.\n\n",
                          r.generation.mean_field ? "mean-field" : "sampled",
                          r.generation.seed_position);
  }
  absl::StrAppend(
      &out,
      "| Approach | Paper | Success (blends) | Per seed | C1 | C2 | C3 | C4 | "
      "C5 | One-hot | Issue-4 C4 (diagnostic) |\n"
      "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const ApproachSummary& s : r.summaries) {
    std::vector<std::string> seeds;
    for (double x : s.seed_success_rates) seeds.push_back(Percent(x));
    const double paper = PaperSuccessPercent(s.approach);
    absl::StrAppendFormat(
        &out,
        "| %s | %s | **%s** (%d/%d) | %s | %s | %s | %s | %s | %s | %s | %s "
        "|\n",
        ApproachTitle(s.approach),
        paper >= 0             ? absl::StrFormat("%.1f%%", paper)
        : IsServed(s.approach) ? std::string("-")
                               : std::string("not run"),
        Percent(s.success_rate),
        s.blend_successes,
        s.blend_runs,
        absl::StrJoin(seeds, " / "),
        Percent(s.c1_rate),
        Percent(s.c2_rate),
        Percent(s.c3_rate),
        Percent(s.c4_rate),
        Percent(s.c5_rate),
        s.one_hot_runs > 0
            ? absl::StrFormat("%d/%d", s.one_hot_successes, s.one_hot_runs)
            : std::string("-"),
        Percent(s.c4_v1_rate));
  }
  absl::StrAppend(&out, "\n");

  // Measures (not criteria).
  absl::StrAppend(
      &out,
      "Measures over the blends (medians, worst in brackets; not criteria):\n\n"
      "| Approach | Net speed / real blend's | Heading drift (deg/s) | Jitter "
      "/ "
      "the styles' real | Foot skating (m/s) | Skating / root speed |\n"
      "|---|---:|---:|---:|---:|---:|\n");
  for (const ApproachSummary& s : r.summaries) {
    absl::StrAppendFormat(
        &out,
        "| %s | %.2f (%.2f) | %.1f (%.1f) | %.2f (%.2f) | %.3f | %.3f |\n",
        ApproachTitle(s.approach),
        s.median_net_speed_ratio,
        s.min_net_speed_ratio,
        s.median_heading_drift,
        s.max_heading_drift,
        s.median_jitter_ratio,
        s.max_jitter_ratio,
        s.median_foot_skating,
        s.median_skating_ratio);
  }
  absl::StrAppendFormat(
      &out,
      "| Real clips (drift over steady walking, skating over 10 s windows) | "
      "1 | %.1f (%.1f) | 1 | %.3f | %.3f |\n\n",
      r.real_median_heading_drift,
      r.real_max_heading_drift,
      r.real_median_foot_skating,
      r.real_median_skating_ratio);

  // Per-check pass rates.
  std::vector<std::string> names;
  for (const ApproachSummary& s : r.summaries) {
    for (const auto& [name, rate] : s.check_pass_rates) {
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        names.push_back(name);
      }
    }
  }
  std::sort(names.begin(), names.end());
  absl::StrAppend(&out,
                  "Pass rate of each check over the blends:\n\n| Check |");
  for (const ApproachSummary& s : r.summaries) {
    absl::StrAppend(&out, " ", ApproachTitle(s.approach), " |");
  }
  absl::StrAppend(&out, "\n|---|");
  for (size_t k = 0; k < r.summaries.size(); ++k)
    absl::StrAppend(&out, "---:|");
  absl::StrAppend(&out, "\n");
  for (const std::string& name : names) {
    absl::StrAppend(&out, "| ", name, " |");
    for (const ApproachSummary& s : r.summaries) {
      const auto it = s.check_pass_rates.find(name);
      absl::StrAppend(
          &out,
          " ",
          it == s.check_pass_rates.end() ? "-" : Percent(it->second),
          " |");
    }
    absl::StrAppend(&out, "\n");
  }
  absl::StrAppend(&out, "\n");

  // Sole failures.
  absl::StrAppend(
      &out,
      "Diagnostic (not a success rate): blends that fail exactly one check, "
      "by that check.\n\n| Approach | Blends failing one check only |\n"
      "|---|---|\n");
  for (const ApproachSummary& s : r.summaries) {
    std::vector<std::string> parts;
    for (const auto& [name, count] : s.sole_failures) {
      parts.push_back(absl::StrCat(name, ": ", count));
    }
    absl::StrAppend(
        &out,
        "| ",
        ApproachTitle(s.approach),
        " | ",
        parts.empty() ? std::string("none") : absl::StrJoin(parts, ", "),
        " |\n");
  }
  absl::StrAppend(&out, "\n");

  // Grids.
  for (const ApproachSummary& s : r.summaries) {
    absl::StrAppendFormat(
        &out,
        "**%s**: successes out of %d seed(s); row = seed style a, "
        "column = style b; diagonal = one-hot.\n\n",
        ApproachTitle(s.approach),
        r.seeds);
    if (!image_dir.empty()) {
      absl::StrAppendFormat(&out,
                            "![%s](%s/heatmap_%s.png)\n\n",
                            ApproachTitle(s.approach),
                            image_dir,
                            ApproachToString(s.approach));
    }
    absl::StrAppend(&out, "| a \\ b |");
    for (const std::string& style : r.styles)
      absl::StrAppend(&out, " ", style, " |");
    absl::StrAppend(&out, "\n|---|");
    for (int j = 0; j < n; ++j) absl::StrAppend(&out, "---:|");
    absl::StrAppend(&out, "\n");
    for (int i = 0; i < n; ++i) {
      absl::StrAppend(&out, "| ", r.styles[i], " |");
      for (int j = 0; j < n; ++j) {
        absl::StrAppend(
            &out,
            " ",
            s.grid(i, j) < 0 ? std::string("-") : absl::StrCat(s.grid(i, j)),
            " |");
      }
      absl::StrAppend(&out, "\n");
    }
    absl::StrAppend(&out, "\n");
  }
  return out;
}

}  // namespace stylemotion::evaluation
