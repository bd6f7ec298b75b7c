#include "models/evaluation/steering_course.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "models/evaluation/judge.h"
#include "models/generate/generator.h"
#include "models/mocap/skeleton.h"
#include "models/model/style_spec.h"
#include "models/motion/preprocessing.h"
#include "models/motion/steering.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Distance(const GroundPoint& a, const GroundPoint& b) {
  return std::hypot(a.first - b.first, a.second - b.second);
}

double Direction(const GroundPoint& from, const GroundPoint& to) {
  return std::atan2(to.second - from.second, to.first - from.first);
}

}  // namespace

absl::StatusOr<std::unique_ptr<Generator>> ServedGenerator(
    std::shared_ptr<const StyleModel> model, const std::string& style,
    uint64_t rng_seed, int gibbs_iterations) {
  absl::StatusOr<std::vector<float>> weights = ParseStyleSpec(*model, style);
  if (!weights.ok()) return weights.status();
  GeneratorOptions options;
  options.style = *weights;
  options.seed_clip = model->seed_clips.front().name;
  options.foot_contact_cleanup = true;
  options.rng_seed = rng_seed;
  options.gibbs_iterations = gibbs_iterations;
  return Generator::Create(std::move(model), options);
}

absl::StatusOr<CourseRun> WalkCourse(std::shared_ptr<const StyleModel> model,
                                     const std::string& style,
                                     const CourseOptions& options) {
  const double fps = model->fps;
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      ServedGenerator(model, style, options.rng_seed, options.gibbs_iterations);
  if (!generator.ok()) return generator.status();
  GeneratedFrame frame;
  // The first second walks straight: the heading hold learns the heading.
  for (int t = 0; t < fps; ++t) (*generator)->Step(&frame);
  CourseRun run;
  run.style = style;
  const GroundPoint start = {frame.pose[0], frame.pose[2]};
  for (const auto& [dx, dz] : options.offsets)
    run.points.push_back({start.first + dx, start.second + dz});
  double path = 0, straight = 0;
  GroundPoint at = start, leg_start = start;
  int frames = 0;
  std::vector<std::vector<double>> rows;
  for (const GroundPoint& point : run.points) {
    LocomotionGoal goal;
    goal.kind = LocomotionGoal::Kind::kWalkTo;
    goal.x = point.first;
    goal.z = point.second;
    if (absl::Status s = (*generator)->SetGoal(goal); !s.ok()) return s;
    double closest = Distance(at, point);
    bool arrived = false;
    for (int t = 0; t < options.max_seconds_per_point * fps && !arrived; ++t) {
      (*generator)->Step(&frame);
      ++frames;
      const GroundPoint next = {frame.pose[0], frame.pose[2]};
      path += Distance(at, next);
      at = next;
      run.path.push_back(at);
      rows.push_back(frame.pose);
      closest = std::min(closest, Distance(at, point));
      arrived = frame.arrived;
    }
    run.closest.push_back(closest);
    if (!arrived) break;
    ++run.points_reached;
    straight += Distance(leg_start, point);
    leg_start = point;
  }
  run.seconds = frames / fps;
  run.poses.resize(
      static_cast<Eigen::Index>(rows.size()),
      rows.empty() ? 0 : static_cast<Eigen::Index>(rows[0].size()));
  for (size_t t = 0; t < rows.size(); ++t)
    for (size_t c = 0; c < rows[t].size(); ++c) run.poses(t, c) = rows[t][c];
  run.path_ratio = straight > 0 ? path / straight : 0;
  return run;
}

absl::StatusOr<HeadingRun> HoldHeading(std::shared_ptr<const StyleModel> model,
                                       const std::string& style,
                                       uint64_t rng_seed) {
  const int fps = static_cast<int>(std::lround(model->fps));
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      ServedGenerator(model, style, rng_seed, 0);
  if (!generator.ok()) return generator.status();
  GeneratedFrame frame;
  for (int t = 0; t < fps; ++t) (*generator)->Step(&frame);
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkAlong;
  goal.x = 1;
  goal.z = 1;
  if (absl::Status s = (*generator)->SetGoal(goal); !s.ok()) return s;
  for (int t = 0; t < 5 * fps; ++t) (*generator)->Step(&frame);
  std::vector<GroundPoint> path;
  for (int t = 0; t < 30 * fps; ++t) {
    (*generator)->Step(&frame);
    path.push_back({frame.pose[0], frame.pose[2]});
  }
  const double commanded = std::atan2(goal.z, goal.x);
  std::vector<double> errors;
  for (size_t t = 3 * fps; t < path.size(); t += fps) {
    const double a = Direction(path[t - 3 * fps], path[t]);
    errors.push_back(std::abs(std::remainder(a - commanded, 2 * kPi)));
  }
  std::sort(errors.begin(), errors.end());
  HeadingRun run;
  run.style = style;
  run.median_error_degrees = errors[errors.size() / 2] * 180 / kPi;
  const double early = Direction(path[0], path[10 * fps - 1]);
  const double late = Direction(path[20 * fps], path[30 * fps - 1]);
  run.drift_degrees_per_second =
      std::abs(std::remainder(late - early, 2 * kPi)) * 180 / kPi / 20;
  return run;
}

namespace {

// The judge's (a, b, weight of a) for a style spec of one or two styles.
absl::Status PairOf(const StyleModel& model, const std::string& style, int* a,
                    int* b, double* weight_a) {
  absl::StatusOr<std::vector<float>> weights = ParseStyleSpec(model, style);
  if (!weights.ok()) return weights.status();
  std::vector<int> named;
  for (size_t s = 0; s < weights->size(); ++s)
    if ((*weights)[s] > 0) named.push_back(static_cast<int>(s));
  if (named.empty() || named.size() > 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("style '", style, "' names ", named.size(),
                     " styles; the judge takes one or two"));
  }
  *a = named[0];
  *b = named.back();
  *weight_a = (*weights)[*a];
  return absl::OkStatus();
}

// Clips of kWindowSeconds cut from `poses`, each judged; adds to the counts.
void JudgeClips(const evaluation::Judge& judge, const MatrixD& poses,
                double fps, int a, int b, double weight_a, int* clips,
                int* passed) {
  const int length =
      static_cast<int>(std::lround(evaluation::kWindowSeconds * fps));
  for (int start = 0; start + length <= poses.rows(); start += length) {
    ++*clips;
    if (judge.Evaluate(poses.middleRows(start, length), a, b, weight_a)
            .success()) {
      ++*passed;
    }
  }
}

}  // namespace

absl::StatusOr<StyleKept> JudgeSteeredAgainstStraight(
    const evaluation::Judge& judge, std::shared_ptr<const StyleModel> model,
    const CourseRun& run, uint64_t rng_seed) {
  int a = 0, b = 0;
  double weight_a = 1;
  RETURN_IF_ERROR(PairOf(*model, run.style, &a, &b, &weight_a));
  const double fps = model->fps;
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      ServedGenerator(model, run.style, rng_seed, 0);
  if (!generator.ok()) return generator.status();
  GeneratedFrame frame;
  for (int t = 0; t < fps; ++t) (*generator)->Step(&frame);
  MatrixD straight(run.poses.rows(), run.poses.cols());
  for (Eigen::Index t = 0; t < straight.rows(); ++t) {
    (*generator)->Step(&frame);
    for (Eigen::Index c = 0; c < straight.cols(); ++c)
      straight(t, c) = frame.pose[c];
  }
  StyleKept kept;
  JudgeClips(judge, run.poses, fps, a, b, weight_a, &kept.steered_clips,
             &kept.steered_passed);
  JudgeClips(judge, straight, fps, a, b, weight_a, &kept.straight_clips,
             &kept.straight_passed);
  return kept;
}

}  // namespace stylemotion
