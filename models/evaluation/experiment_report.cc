// The experiment's report: JSON (every run and summary) and the markdown
// tables of docs/EVALUATION.md.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iterator>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "models/evaluation/experiment.h"
#include "models/evaluation/style_cues.h"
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

}  // namespace

// Each style's reference figures.
Json ReferencesJson(const Judge& judge) {
  const RealClips& clips = judge.clips();
  Json references = Json::object();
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
  return references;
}

// One approach's summary.
Json ApproachJson(const ApproachSummary& s) {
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
  return Json({{"approach", ApproachToString(s.approach)},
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

// One run's verdict and measurements.
Json RunJson(const ExperimentRun& run, const RealClips& clips) {
  const Verdict& v = run.verdict;
  const MotionMeasures& m = v.measurement.motion;
  Json probabilities = Json::array();
  for (double x : v.measurement.style_probabilities) {
    probabilities.push_back(JsonNumber(x));
  }
  return Json(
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
       {"style_position", run.one_hot() || v.measurement.moving_windows == 0
                              ? Json()
                              : Json(JsonNumber(v.position.t))},
       {"cues", CuesJson(v.measurement.cues)},
       {"style_probabilities", std::move(probabilities)}});
}

// One run (summary, reference) per line keeps the committed file readable
// and its diffs small.
std::string DumpReport(const Json& out) {
  std::string text = "{\n";
  for (auto it = out.begin(); it != out.end(); ++it) {
    absl::StrAppend(&text, "  ", Dump(Json(it.key())), ": ");
    const Json& value = it.value();
    if (it.key() == "runs" || it.key() == "approaches") {
      text += "[\n";
      for (size_t k = 0; k < value.size(); ++k) {
        absl::StrAppend(&text, "    ", Dump(value[k]),
                        k + 1 < value.size() ? ",\n" : "\n");
      }
      text += "  ]";
    } else if (it.key() == "references") {
      text += "{\n";
      for (auto ref = value.begin(); ref != value.end(); ++ref) {
        absl::StrAppend(&text, "    ", Dump(Json(ref.key())), ": ",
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
  out["references"] = ReferencesJson(judge);
  out["real_median_foot_skating"] = JsonNumber(r.real_median_foot_skating);
  out["real_median_heading_drift"] = JsonNumber(r.real_median_heading_drift);
  Json& approaches = out["approaches"] = Json::array();
  for (const ApproachSummary& s : r.summaries)
    approaches.push_back(ApproachJson(s));
  Json& runs = out["runs"] = Json::array();
  for (const ExperimentRun& run : r.runs) runs.push_back(RunJson(run, clips));
  return DumpReport(out);
}

// Pass rate of each check, a column per approach.
void AppendCheckTable(const ExperimentResult& r, std::string* out_text) {
  std::string& out = *out_text;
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
          &out, " ", it == s.check_pass_rates.end() ? "-" : Percent(it->second),
          " |");
    }
    absl::StrAppend(&out, "\n");
  }
  absl::StrAppend(&out, "\n");
}

// Blends that fail exactly one check, by that check.
void AppendSoleFailures(const ExperimentResult& r, std::string* out_text) {
  std::string& out = *out_text;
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
        &out, "| ", ApproachTitle(s.approach), " | ",
        parts.empty() ? std::string("none") : absl::StrJoin(parts, ", "),
        " |\n");
  }
  absl::StrAppend(&out, "\n");
}

// Each approach's outcome grid (row: style a, column: style b).
void AppendGrids(const ExperimentResult& r, const std::string& image_dir,
                 std::string* out_text) {
  std::string& out = *out_text;
  const int n = static_cast<int>(r.styles.size());
  for (const ApproachSummary& s : r.summaries) {
    absl::StrAppendFormat(
        &out,
        "**%s**: successes out of %d seed(s); row = seed style a, "
        "column = style b; diagonal = one-hot.\n\n",
        ApproachTitle(s.approach), r.seeds);
    if (!image_dir.empty()) {
      absl::StrAppendFormat(&out, "![%s](%s/heatmap_%s.png)\n\n",
                            ApproachTitle(s.approach), image_dir,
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
            &out, " ",
            s.grid(i, j) < 0 ? std::string("-") : absl::StrCat(s.grid(i, j)),
            " |");
      }
      absl::StrAppend(&out, "\n");
    }
    absl::StrAppend(&out, "\n");
  }
}

std::string ExperimentToMarkdown(const ExperimentResult& r, const Judge& judge,
                                 const std::string& image_dir) {
  std::string out;
  const int n = static_cast<int>(r.styles.size());
  absl::StrAppendFormat(
      &out,
      "%d styles (%s), %d ordered blends x %d seed(s) per approach, %.0f s "
      "judged "
      "after the seed at %.0f fps; Gibbs iterations: FCRBM %d, HFCRBM %d. "
      "Wall time %.0f s.\n\n",
      n, absl::StrJoin(r.styles, ", "), n * (n - 1), r.seeds, r.seconds,
      judge.clips().fps, r.fcrbm_gibbs, r.hfcrbm_gibbs, r.wall_seconds);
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
        Percent(s.success_rate), s.blend_successes, s.blend_runs,
        absl::StrJoin(seeds, " / "), Percent(s.c1_rate), Percent(s.c2_rate),
        Percent(s.c3_rate), Percent(s.c4_rate), Percent(s.c5_rate),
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
        ApproachTitle(s.approach), s.median_net_speed_ratio,
        s.min_net_speed_ratio, s.median_heading_drift, s.max_heading_drift,
        s.median_jitter_ratio, s.max_jitter_ratio, s.median_foot_skating,
        s.median_skating_ratio);
  }
  absl::StrAppendFormat(
      &out,
      "| Real clips (drift over steady walking, skating over 10 s windows) | "
      "1 | %.1f (%.1f) | 1 | %.3f | %.3f |\n\n",
      r.real_median_heading_drift, r.real_max_heading_drift,
      r.real_median_foot_skating, r.real_median_skating_ratio);

  AppendCheckTable(r, &out);
  AppendSoleFailures(r, &out);
  AppendGrids(r, image_dir, &out);
  return out;
}

}  // namespace stylemotion::evaluation
