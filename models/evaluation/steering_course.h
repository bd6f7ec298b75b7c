// Steering measured as issue 24 states it, on served generation (multi-path,
// foot-contact cleanup): a course of waypoints walked point by point, and a
// commanded heading held for 30 s. stylemotion-steer reports these; the tests
// assert them.
#ifndef STYLEMOTION_MODELS_EVALUATION_STEERING_COURSE_H_
#define STYLEMOTION_MODELS_EVALUATION_STEERING_COURSE_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "models/generate/generator.h"
#include "models/model/model.h"

namespace stylemotion {

using GroundPoint = std::pair<double, double>;  // native (x, z), metres

struct CourseOptions {
  // Points relative to where the walk is after its first second: 5 points
  // 3-6 m apart, turns of 60-150 degrees between legs.
  std::vector<GroundPoint> offsets = {{0, 4}, {3, 7}, {6, 4}, {3, 0}, {0, 3}};
  double max_seconds_per_point = 30;
  uint64_t rng_seed = 3;
  int gibbs_iterations = 0;  // 0: the model's default
};

struct CourseRun {
  std::string style;                // as given, "march=0.5,quickwalk=0.5"
  std::vector<GroundPoint> points;  // absolute
  std::vector<double> closest;      // per point, metres, as served
  int points_reached = 0;           // arrival events, in order
  double seconds = 0;               // from the first goal to the last arrival
  // Root path walked / the straight legs from the start through the points:
  // 1 is a straight line; circling a point shows as a large ratio.
  double path_ratio = 0;
  std::vector<GroundPoint> path;  // served root positions, per frame
  MatrixD poses;                  // the served pose rows of the course
};

// A generator as a default served session runs (the foot-contact cleanup,
// seeded from the model's first seed clip); `style` as ParseStyleSpec reads
// it.
absl::StatusOr<std::unique_ptr<Generator>> ServedGenerator(
    std::shared_ptr<const StyleModel> model, const std::string& style,
    uint64_t rng_seed, int gibbs_iterations = 0);

// `style` as ParseStyleSpec reads it.
absl::StatusOr<CourseRun> WalkCourse(std::shared_ptr<const StyleModel> model,
                                     const std::string& style,
                                     const CourseOptions& options = {});

struct HeadingRun {
  std::string style;
  // Travel direction over 3 s windows (two or more gait cycles) against the
  // commanded one, over 30 s after a 5 s turn.
  double median_error_degrees = 0;
  // Direction of the last 10 s of path against the first 10 s, per second.
  double drift_degrees_per_second = 0;
};

// Walks along native (1, 1) (a 45-135 degree turn from the seed's way).
absl::StatusOr<HeadingRun> HoldHeading(std::shared_ptr<const StyleModel> model,
                                       const std::string& style,
                                       uint64_t rng_seed = 5);

namespace evaluation {
class Judge;
}

// Judge v2 on a steered course and on a straight walk of the same style, seed
// and length (no goal), each cut into kWindowSeconds clips: the style is kept
// while steering when the steered clips pass about as often.
struct StyleKept {
  int steered_clips = 0, steered_passed = 0;
  int straight_clips = 0, straight_passed = 0;
};
absl::StatusOr<StyleKept> JudgeSteeredAgainstStraight(
    const evaluation::Judge& judge, std::shared_ptr<const StyleModel> model,
    const CourseRun& run, uint64_t rng_seed);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_EVALUATION_STEERING_COURSE_H_
