#include "models/evaluation/weight_sweep.h"

#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "common/config_error.h"

namespace stylemotion::evaluation {

absl::Status Validate(const WeightSweepOptions& o) {
  auto invalid = [](const std::string& field, const std::string& value,
                    const std::string& rule) {
    return ConfigurationError(absl::StrCat("WeightSweepOptions::", field),
                              value, rule);
  };
  if (o.weights.empty()) return invalid("weights", "{}", "not empty");
  for (size_t i = 0; i < o.weights.size(); ++i) {
    if (!(o.weights[i] > 0 && o.weights[i] < 1)) {
      return invalid(absl::StrCat("weights[", i, "]"),
                     absl::StrCat(o.weights[i]), "in (0, 1)");
    }
  }
  if (o.approaches.empty()) return invalid("approaches", "{}", "not empty");
  for (Approach a : o.approaches) {
    if (IsServed(a)) {
      // The cleanup moves the root only; the classifier never sees it.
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
  if (!(o.seconds >= 2 && o.seconds <= 600)) {
    return invalid("seconds", absl::StrCat(o.seconds), "in [2, 600]");
  }
  if (absl::Status s = Validate(o.generation); !s.ok()) return s;
  if (o.threads < 1 || o.threads > 64) {
    return invalid("threads", absl::StrCat(o.threads), "in [1, 64]");
  }
  return absl::OkStatus();
}

namespace {

// The styles to sweep (indices into the judge's clips), checked against the
// models the approaches need.
absl::StatusOr<std::vector<int>> SweepStyles(
    const std::shared_ptr<const StyleModel>& fcrbm,
    const std::shared_ptr<const StyleModel>& hfcrbm, const RealClips& clips,
    const WeightSweepOptions& options) {
  std::vector<int> styles;
  if (options.styles.empty()) {
    for (int s = 0; s < clips.num_styles(); ++s) styles.push_back(s);
  }
  for (const std::string& name : options.styles) {
    const int s = clips.Find(name);
    if (s < 0) {
      return absl::NotFoundError(
          absl::StrCat("style '", name, "' has no training clip in the judge"));
    }
    styles.push_back(s);
  }
  for (Approach a : options.approaches) {
    if (a == Approach::kAnimationBlend) continue;
    const auto& model = UsesHfcrbm(a) ? hfcrbm : fcrbm;
    if (model == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat(
          "no ", UsesHfcrbm(a) ? "HFCRBM" : "FCRBM", " model for the sweep"));
    }
    for (int s : styles) {
      if (model->FindStyle(clips.clips[s].style) < 0 ||
          model->FindSeedClip(clips.clips[s].style) == nullptr) {
        return absl::NotFoundError(absl::StrCat(
            "a model has no style or seed clip '", clips.clips[s].style, "'"));
      }
    }
  }

  return styles;
}

// One judged clip into its point's sums.
void AddToPoint(const Verdict& verdict, int a, int b, WeightSweepPoint* point) {
  const std::vector<double>& p = verdict.measurement.style_probabilities;
  const double pa = p[a], pb = p[b];
  int top = 0;
  for (int s = 1; s < static_cast<int>(p.size()); ++s) {
    if (p[s] > p[top]) top = s;
  }
  ++point->clips;
  point->mean_p_a += pa;
  point->mean_p_b += pb;
  point->mean_p_other += std::max(0.0, 1 - pa - pb);
  point->top_a += top == a;
  point->top_b += top == b;
  point->top_other += top != a && top != b;
  point->c4_blend_rate += verdict.c4_v1;
  if (verdict.measurement.moving_windows > 0) {
    point->mean_position += verdict.position.t;
    ++point->positioned_clips;
  }
  point->c4_rate += verdict.c4;
  point->c5_rate += verdict.c5;
  point->success_rate += verdict.success();
}

// Sums into means.
void Normalise(WeightSweepPoint* point) {
  const double n = std::max(1, point->clips);
  point->mean_p_a /= n;
  point->mean_p_b /= n;
  point->mean_p_other /= n;
  point->top_a /= n;
  point->top_b /= n;
  point->top_other /= n;
  point->c4_blend_rate /= n;
  point->mean_position /= std::max(1, point->positioned_clips);
  point->c4_rate /= n;
  point->c5_rate /= n;
  point->success_rate /= n;
}

}  // namespace

absl::StatusOr<std::vector<WeightSweepPoint>> RunWeightSweep(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm, const Judge& judge,
    const WeightSweepOptions& options,
    std::vector<WeightSweepClip>* clips_out) {
  if (absl::Status s = Validate(options); !s.ok()) return s;
  const RealClips& clips = judge.clips();
  absl::StatusOr<std::vector<int>> resolved =
      SweepStyles(fcrbm, hfcrbm, clips, options);
  if (!resolved.ok()) return resolved.status();
  const std::vector<int>& styles = *resolved;

  struct Job {
    int point = 0;
    int a = 0, b = 0;
  };
  std::vector<WeightSweepPoint> points;
  std::vector<Job> jobs;
  for (Approach approach : options.approaches) {
    for (double weight : options.weights) {
      WeightSweepPoint point;
      point.approach = options.served ? ServedOf(approach) : approach;
      point.weight_a = weight;
      points.push_back(point);
      for (int a : styles) {
        for (int b : styles) {
          if (a != b) {
            jobs.push_back({static_cast<int>(points.size()) - 1, a, b});
          }
        }
      }
    }
  }

  std::map<const StyleModel*, FootContactCalibration> calibrations;
  if (options.served) {
    for (const auto& model : {fcrbm, hfcrbm}) {
      if (model == nullptr) continue;
      auto calibration = CalibrateFootContact(*model, options.served_cleanup);
      if (!calibration.ok()) return calibration.status();
      calibrations[model.get()] = *calibration;
    }
  }
  if (clips_out != nullptr) clips_out->clear();
  const int frames = static_cast<int>(std::lround(options.seconds * clips.fps));
  std::atomic<int> next{0};
  std::mutex mutex;
  absl::Status error;
  int done = 0;
  auto worker = [&] {
    for (;;) {
      const int index = next.fetch_add(1);
      if (index >= static_cast<int>(jobs.size())) return;
      const Job& job = jobs[index];
      const WeightSweepPoint& point = points[job.point];
      const absl::StatusOr<MatrixD> poses =
          BlendClip(point.approach, clips, fcrbm, hfcrbm, job.a, job.b,
                    point.weight_a, options.seed, frames, options.generation);
      Verdict verdict;
      if (poses.ok()) {
        if (options.served && point.approach != Approach::kAnimationBlend) {
          const StyleModel& model =
              UsesHfcrbm(point.approach) ? *hfcrbm : *fcrbm;
          verdict = judge.Evaluate(
              CleanFootContact(model.skeleton, calibrations.at(&model), *poses,
                               options.served_cleanup),
              job.a, job.b, point.weight_a);
        } else {
          verdict = judge.Evaluate(*poses, job.a, job.b, point.weight_a);
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (!poses.ok()) {
        if (error.ok()) error = poses.status();
        continue;
      }
      WeightSweepPoint& out = points[job.point];
      if (clips_out != nullptr) {
        const bool moving = verdict.measurement.moving_windows > 0;
        clips_out->push_back({point.approach, point.weight_a, job.a, job.b,
                              moving ? verdict.position.t
                                     : std::numeric_limits<double>::quiet_NaN(),
                              verdict.measurement.motion.net_speed.speed,
                              verdict.measurement.cues});
      }
      AddToPoint(verdict, job.a, job.b, &out);
      ++done;
      if (options.progress) {
        options.progress(done, static_cast<int>(jobs.size()));
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < options.threads; ++t) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  if (!error.ok()) return error;
  for (WeightSweepPoint& point : points) Normalise(&point);
  return points;
}

std::string WeightSweepToMarkdown(const std::vector<WeightSweepPoint>& points) {
  std::string out =
      "| Approach | weight of a | clips | position t | C4 | C5 | success | "
      "issue-4: mean P(a) | P(b) | P(other) | its C4 |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const WeightSweepPoint& p : points) {
    absl::StrAppendFormat(
        &out,
        "| %s | %.2f | %d | %.2f | %.0f%% | %.0f%% | %.0f%% | %.2f | %.2f | "
        "%.2f | %.0f%% |\n",
        ApproachTitle(p.approach), p.weight_a, p.clips, p.mean_position,
        100 * p.c4_rate, 100 * p.c5_rate, 100 * p.success_rate, p.mean_p_a,
        p.mean_p_b, p.mean_p_other, 100 * p.c4_blend_rate);
  }
  return out;
}

namespace {

// Whether x, y, z move one way (both steps of the same sign, or none).
bool Monotone(double x, double y, double z) {
  return ((y - x) * (z - y) >= 0) && std::isfinite(x + y + z);
}

}  // namespace

std::string StyleControllerToMarkdown(const std::vector<WeightSweepClip>& clips,
                                      double low, double mid, double high) {
  // [approach][a][b] -> clip index per weight.
  std::map<std::tuple<Approach, int, int>,
           std::array<const WeightSweepClip*, 3>>
      pairs;
  for (const WeightSweepClip& c : clips) {
    if (c.a >= c.b) continue;
    const int k = std::abs(c.weight_a - low) < 1e-9    ? 0
                  : std::abs(c.weight_a - mid) < 1e-9  ? 1
                  : std::abs(c.weight_a - high) < 1e-9 ? 2
                                                       : -1;
    if (k < 0) continue;
    auto [it, inserted] = pairs.try_emplace({c.approach, c.a, c.b});
    if (inserted) it->second.fill(nullptr);
    it->second[k] = &c;
  }
  std::map<Approach, std::array<int, 3 + kNumCues>> counts;
  for (const auto& [key, at] : pairs) {
    if (!at[0] || !at[1] || !at[2]) continue;
    std::array<int, 3 + kNumCues>& n = counts[std::get<0>(key)];
    ++n[0];
    // t falls as a's weight rises: t(low) > t(mid) > t(high).
    n[1] +=
        at[0]->position > at[1]->position && at[1]->position > at[2]->position;
    n[2] += Monotone(at[0]->net_speed, at[1]->net_speed, at[2]->net_speed);
    for (int k = 0; k < kNumCues; ++k) {
      n[3 + k] += Monotone(at[0]->cues[k], at[1]->cues[k], at[2]->cues[k]);
    }
  }
  if (counts.empty()) return "";
  std::string out = absl::StrFormat(
      "Style controller: pairs a < b at weights %.1f / %.1f / %.1f of a.\n\n"
      "| Approach | pairs | positions in order | net speed monotone |",
      low, mid, high);
  for (int k = 0; k < kNumCues; ++k) {
    absl::StrAppend(&out, " ", CueName(k), " monotone |");
  }
  absl::StrAppend(&out, "\n|---|---:|---:|---:|");
  for (int k = 0; k < kNumCues; ++k) absl::StrAppend(&out, "---:|");
  absl::StrAppend(&out, "\n");
  for (const auto& [approach, n] : counts) {
    absl::StrAppendFormat(&out, "| %s | %d |", ApproachTitle(approach), n[0]);
    for (int k = 1; k < 3 + kNumCues; ++k) {
      absl::StrAppendFormat(&out, " %.0f%% |", 100.0 * n[k] / n[0]);
    }
    absl::StrAppend(&out, "\n");
  }
  return out;
}

}  // namespace stylemotion::evaluation
