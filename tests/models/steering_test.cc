// Steering on the default HFCRBM, served (multi-path, foot-contact cleanup): a
// walk reaches every point of a course, and holds a commanded heading. The
// figures printed here are the ones docs/EVALUATION.md ("Steering") quotes.
#include "models/motion/steering.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/model/style_spec.h"
#include "tests/models/test_util.h"

namespace stylemotion {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::shared_ptr<const StyleModel> DefaultHfcrbm() {
  static const std::shared_ptr<const StyleModel> model = [] {
    auto loaded = ReadModelFile(testing::SourceDir() +
                                "/models/trained/default_hfcrbm.smm");
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    return std::make_shared<const StyleModel>(loaded.ok() ? *std::move(loaded)
                                                          : StyleModel{});
  }();
  return model;
}

std::unique_ptr<Generator> ServedGenerator(const std::string& style,
                                           uint64_t seed) {
  std::shared_ptr<const StyleModel> model = DefaultHfcrbm();
  GeneratorOptions options;
  auto weights = ParseStyleSpec(*model, style);
  EXPECT_TRUE(weights.ok()) << weights.status();
  options.style = *weights;
  options.seed_clip = model->seed_clips.front().name;
  options.foot_contact_cleanup = true;
  options.rng_seed = seed;
  auto generator = Generator::Create(model, options);
  EXPECT_TRUE(generator.ok()) << generator.status();
  return generator.ok() ? *std::move(generator) : nullptr;
}

// Unit tests of the controller alone.
TEST(Steering, TurnsTowardAPointAtTheBoundedRate) {
  SteeringOptions options;
  options.max_turn_degrees_per_second = 30;
  Steering steering(30, options);
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkTo;
  goal.x = -10;  // behind a walker travelling along +z ... far to the side
  goal.z = 0;
  steering.SetGoal(goal);
  steering.Observe(0, 0, 0);
  // Travel = heading + pi/2 before any measurement: heading 0 walks along +z.
  const double next = steering.NextHeading(0);
  EXPECT_NEAR(std::abs(next), 1.0 * kPi / 180, 1e-9);  // 30 deg/s at 30 fps
  EXPECT_EQ(steering.state(), LocomotionState::kTurning);
}

TEST(Steering, NoGoalHoldsTheHeading) {
  Steering steering(30);
  steering.Observe(1, 2, 0.7);
  EXPECT_EQ(steering.NextHeading(0.7), 0.7);
  EXPECT_EQ(steering.state(), LocomotionState::kWalking);
  EXPECT_FALSE(steering.arrived());
}

TEST(Steering, ArrivesOnceWithinTheRadiusThenWalksOn) {
  Steering steering(30);
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkTo;
  goal.x = 1;
  goal.z = 0;
  steering.SetGoal(goal);
  steering.Observe(0.5, 0, 0);
  EXPECT_FALSE(steering.arrived());
  steering.Observe(0.8, 0, 0);
  EXPECT_TRUE(steering.arrived());
  EXPECT_EQ(steering.goal().kind, LocomotionGoal::Kind::kFree);
  steering.NextHeading(0);
  EXPECT_FALSE(steering.arrived());
}

struct CourseResult {
  std::vector<double> closest;  // metres, per point
  int frames = 0;
  bool all_arrived = false;
  double path_metres = 0;  // root path walked, goal set to last arrival
};

// Walks the course point by point, each within `max_seconds`.
CourseResult WalkCourse(Generator* generator,
                        const std::vector<std::pair<double, double>>& course,
                        double max_seconds) {
  CourseResult result;
  GeneratedFrame frame;
  const double fps = 30;
  // The first second walks straight: the hold learns the heading.
  for (int t = 0; t < fps; ++t) generator->Step(&frame);
  result.all_arrived = true;
  for (const auto& [x, z] : course) {
    LocomotionGoal goal;
    goal.kind = LocomotionGoal::Kind::kWalkTo;
    goal.x = x;
    goal.z = z;
    EXPECT_TRUE(generator->SetGoal(goal).ok());
    double closest = 1e9;
    bool arrived = false;
    double px = frame.pose[0], pz = frame.pose[2];
    for (int t = 0; t < max_seconds * fps && !arrived; ++t) {
      generator->Step(&frame);
      ++result.frames;
      result.path_metres += std::hypot(frame.pose[0] - px, frame.pose[2] - pz);
      px = frame.pose[0];
      pz = frame.pose[2];
      closest =
          std::min(closest, std::hypot(frame.pose[0] - x, frame.pose[2] - z));
      arrived = frame.arrived;
    }
    result.closest.push_back(closest);
    result.all_arrived = result.all_arrived && arrived;
  }
  return result;
}

// A course of 5 points 3-6 m apart, turns of 60-150 degrees between legs,
// laid out from where the walk is after its first second.
std::vector<std::pair<double, double>> Course(const GeneratedFrame& start) {
  const double x0 = start.pose[0], z0 = start.pose[2];
  const std::vector<std::pair<double, double>> offsets = {
      {0, 4}, {3, 7}, {6, 4}, {3, 0}, {0, 3}};
  std::vector<std::pair<double, double>> course;
  for (const auto& [dx, dz] : offsets) course.push_back({x0 + dx, z0 + dz});
  return course;
}

// Every style and four 50/50 blends: each point reached within 0.25 m, and
// no circling (the path at most 1.5x the straight legs between the points).
TEST(SteeringOnTheDefaultModel, ReachesEveryPointOfACourse) {
  const std::vector<std::string> styles = {"march=1",
                                           "quickwalk=1",
                                           "slowwalk=1",
                                           "sadwalk=1",
                                           "sexywalk=1",
                                           "machowalk=1",
                                           "shywalk=1",
                                           "normalwalk=1",
                                           "march=0.5,quickwalk=0.5",
                                           "sadwalk=0.5,machowalk=0.5",
                                           "slowwalk=0.5,sexywalk=0.5",
                                           "shywalk=0.5,normalwalk=0.5"};
  for (const std::string& style : styles) {
    std::unique_ptr<Generator> generator = ServedGenerator(style, 3);
    ASSERT_NE(generator, nullptr);
    GeneratedFrame first;
    generator->Step(&first);
    const auto course = Course(first);
    const CourseResult result = WalkCourse(generator.get(), course, 30);
    double straight = 0, x = first.pose[0], z = first.pose[2];
    for (const auto& [px, pz] : course) {
      straight += std::hypot(px - x, pz - z);
      x = px;
      z = pz;
    }
    std::string closest;
    for (double d : result.closest) closest += " " + std::to_string(d);
    std::printf(
        "course %-28s %5.1f s arrived %d path/straight %.2f closest:%s\n",
        style.c_str(), result.frames / 30.0, result.all_arrived,
        result.path_metres / straight, closest.c_str());
    EXPECT_TRUE(result.all_arrived) << style;
    EXPECT_LT(result.path_metres, 1.5 * straight) << style;
  }
}

// A commanded direction is walked: the travel direction over 3 s windows
// stays within 5 degrees (median) of it, and drifts under 1 deg/s over 30 s.
TEST(SteeringOnTheDefaultModel, HoldsACommandedHeading) {
  for (const std::string style :
       {"march=1", "sadwalk=1", "march=0.5,quickwalk=0.5"}) {
    std::unique_ptr<Generator> generator = ServedGenerator(style, 5);
    ASSERT_NE(generator, nullptr);
    GeneratedFrame frame;
    for (int t = 0; t < 30; ++t) generator->Step(&frame);
    LocomotionGoal goal;
    goal.kind = LocomotionGoal::Kind::kWalkAlong;
    goal.x = 1;  // native +x: a quarter turn from the seed's direction
    goal.z = 1;
    ASSERT_TRUE(generator->SetGoal(goal).ok());
    // Turn first (up to 5 s), then 30 s along it.
    for (int t = 0; t < 150; ++t) generator->Step(&frame);
    std::vector<double> xs, zs;
    for (int t = 0; t < 900; ++t) {
      generator->Step(&frame);
      xs.push_back(frame.pose[0]);
      zs.push_back(frame.pose[2]);
    }
    const double commanded = std::atan2(goal.z, goal.x);
    std::vector<double> errors;
    std::vector<double> angles;
    // 3 s windows: two or more gait cycles, so the hips' sway cancels.
    for (size_t t = 90; t < xs.size(); t += 30) {
      const double a = std::atan2(zs[t] - zs[t - 90], xs[t] - xs[t - 90]);
      angles.push_back(a);
      errors.push_back(std::abs(std::remainder(a - commanded, 2 * kPi)));
    }
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    const double median_degrees = sorted[sorted.size() / 2] * 180 / kPi;
    // Drift: the whole 30 s path's direction against its first 10 s.
    const double early = std::atan2(zs[299] - zs[0], xs[299] - xs[0]);
    const double late = std::atan2(zs[899] - zs[600], xs[899] - xs[600]);
    const double drift = std::abs(std::remainder(late - early, 2 * kPi)) * 180 /
                         kPi / 20;  // deg/s between the windows' middles
    std::printf("heading %-24s median error %.1f deg, drift %.2f deg/s\n",
                style.c_str(), median_degrees, drift);
    EXPECT_LE(median_degrees, 5) << style;
    EXPECT_LE(drift, 1) << style;
  }
}

}  // namespace
}  // namespace stylemotion
