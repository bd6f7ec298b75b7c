#include "models/evaluation/weight_sweep.h"

#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace stylemotion::evaluation {

absl::Status Validate(const WeightSweepOptions& o) {
  if (o.weights.empty()) return absl::InvalidArgumentError("no sweep weights");
  for (double w : o.weights) {
    if (!(w > 0 && w < 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("sweep weight ", w, " is not in (0, 1)"));
    }
  }
  if (o.approaches.empty()) {
    return absl::InvalidArgumentError("no sweep approaches");
  }
  for (Approach a : o.approaches) {
    if (IsServed(a)) {
      // The cleanup moves the root only; the classifier never sees it.
      return absl::InvalidArgumentError(absl::StrCat(
          "sweep approach ", ApproachToString(a), " is a served row"));
    }
  }
  const std::set<std::string> distinct(o.styles.begin(), o.styles.end());
  if ((!o.styles.empty() && o.styles.size() < 2) ||
      distinct.size() != o.styles.size()) {
    return absl::InvalidArgumentError(
        "sweep needs at least 2 different styles");
  }
  if (!(o.seconds >= 2 && o.seconds <= 600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("sweep seconds ", o.seconds, " not in [2, 600]"));
  }
  if (absl::Status s = Validate(o.generation); !s.ok()) return s;
  if (o.threads < 1 || o.threads > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("sweep threads = ", o.threads, "; must be in [1, 64]"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<WeightSweepPoint>> RunWeightSweep(
    std::shared_ptr<const StyleModel> fcrbm,
    std::shared_ptr<const StyleModel> hfcrbm,
    const Judge& judge,
    const WeightSweepOptions& options) {
  if (absl::Status s = Validate(options); !s.ok()) return s;
  const RealClips& clips = judge.clips();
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

  struct Job {
    int point = 0;
    int a = 0, b = 0;
  };
  std::vector<WeightSweepPoint> points;
  std::vector<Job> jobs;
  for (Approach approach : options.approaches) {
    for (double weight : options.weights) {
      WeightSweepPoint point;
      point.approach = approach;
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
      const absl::StatusOr<MatrixD> poses = BlendClip(point.approach,
                                                      clips,
                                                      fcrbm,
                                                      hfcrbm,
                                                      job.a,
                                                      job.b,
                                                      point.weight_a,
                                                      options.seed,
                                                      frames,
                                                      options.generation);
      Verdict verdict;
      if (poses.ok())
        verdict = judge.Evaluate(*poses, job.a, job.b, point.weight_a);
      const std::vector<double>& p = verdict.measurement.style_probabilities;
      std::lock_guard<std::mutex> lock(mutex);
      if (!poses.ok()) {
        if (error.ok()) error = poses.status();
        continue;
      }
      WeightSweepPoint& out = points[job.point];
      const double pa = p[job.a], pb = p[job.b];
      int top = 0;
      for (int s = 1; s < static_cast<int>(p.size()); ++s) {
        if (p[s] > p[top]) top = s;
      }
      ++out.clips;
      out.mean_p_a += pa;
      out.mean_p_b += pb;
      out.mean_p_other += std::max(0.0, 1 - pa - pb);
      out.top_a += top == job.a;
      out.top_b += top == job.b;
      out.top_other += top != job.a && top != job.b;
      out.c4_blend_rate += verdict.c4_v1;
      if (verdict.measurement.moving_windows > 0) {
        out.mean_position += verdict.position.t;
        ++out.positioned_clips;
      }
      out.c4_rate += verdict.c4;
      out.c5_rate += verdict.c5;
      out.success_rate += verdict.success();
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
  for (WeightSweepPoint& point : points) {
    const double n = std::max(1, point.clips);
    point.mean_p_a /= n;
    point.mean_p_b /= n;
    point.mean_p_other /= n;
    point.top_a /= n;
    point.top_b /= n;
    point.top_other /= n;
    point.c4_blend_rate /= n;
    point.mean_position /= std::max(1, point.positioned_clips);
    point.c4_rate /= n;
    point.c5_rate /= n;
    point.success_rate /= n;
  }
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
        ApproachTitle(p.approach),
        p.weight_a,
        p.clips,
        p.mean_position,
        100 * p.c4_rate,
        100 * p.c5_rate,
        100 * p.success_rate,
        p.mean_p_a,
        p.mean_p_b,
        p.mean_p_other,
        100 * p.c4_blend_rate);
  }
  return out;
}

}  // namespace stylemotion::evaluation
