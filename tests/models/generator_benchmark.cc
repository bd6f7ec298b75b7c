// Time per generated frame of one session, for each of the four modes, on the
// default models. Prints the docs/design/models.md FLOP count per frame and the
// GFLOP/s achieved.
//
//   build/tests/models/generator_benchmark --benchmark_counters_tabular=true
//
// Arguments: gibbs = Gibbs iterations per frame, styles = 1 (march) or 2 (50/50
// march + quickwalk).
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/motion/foot_contact.h"
#include "tests/models/benchmark_util.h"

namespace stylemotion {
namespace {

void BM_GenerateFrame(benchmark::State& state, ModelKind kind,
                      InterpolationMode mode) {
  static auto fcrbm = LoadDefaultModel(ModelKind::kFcrbm);
  static auto hfcrbm = LoadDefaultModel(ModelKind::kHfcrbm);
  const auto& model = kind == ModelKind::kFcrbm ? fcrbm : hfcrbm;
  GeneratorOptions options;
  options.mode = mode;
  // range(1) styles: 1 = march alone (the reference's single-style case), 2 =
  // 50/50 march + quickwalk.
  const int styles = static_cast<int>(state.range(1));
  options.style.assign(model->num_styles(), 0.0f);
  for (int s = 0; s < styles; ++s) options.style[s] = 1.0f / styles;
  options.seed_clip = model->style_names[0];
  options.gibbs_iterations = static_cast<int>(state.range(0));
  auto generator = Generator::Create(model, options);
  if (!generator.ok()) {
    state.SkipWithError(std::string(generator.status().message()).c_str());
    return;
  }
  GeneratedFrame frame;
  for (auto _ : state) {
    (*generator)->Step(&frame);
    benchmark::DoNotOptimize(frame.pose.data());
  }
  const int paths = mode == InterpolationMode::kMultiPath ? styles : 1;
  const double flops =
      2 * NotesMacsPerFrame(*model, paths, options.gibbs_iterations);
  state.counters["MFLOP/frame"] = flops / 1e6;
  state.counters["GFLOP/s"] = benchmark::Counter(
      flops * state.iterations() / 1e9, benchmark::Counter::kIsRate);
  state.counters["frames/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_GenerateFrame, fcrbm_label, ModelKind::kFcrbm,
                  InterpolationMode::kStyleLabel)
    ->ArgsProduct({{100, 30}, {1, 2}})
    ->ArgNames({"gibbs", "styles"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_GenerateFrame, fcrbm_multipath, ModelKind::kFcrbm,
                  InterpolationMode::kMultiPath)
    ->ArgsProduct({{100, 30}, {1, 2}})
    ->ArgNames({"gibbs", "styles"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_GenerateFrame, hfcrbm_label, ModelKind::kHfcrbm,
                  InterpolationMode::kStyleLabel)
    ->ArgsProduct({{100, 30}, {1, 2}})
    ->ArgNames({"gibbs", "styles"})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_GenerateFrame, hfcrbm_multipath, ModelKind::kHfcrbm,
                  InterpolationMode::kMultiPath)
    ->ArgsProduct({{100, 30}, {1, 2}})
    ->ArgNames({"gibbs", "styles"})
    ->Unit(benchmark::kMicrosecond);

// Time per frame of the served foot-contact cleanup on a generated 50/50
// march + quickwalk clip (150 frames, replayed): range(0) = 0 moves the root
// only (with the heading hold and the pace floor), 1 also holds planted feet
// with leg IK (opt-in); range(1) = 1 smooths the pose last (with range(0) = 0:
// the server's default).
void BM_FootContactCleanup(benchmark::State& state) {
  static auto model = LoadDefaultModel(ModelKind::kHfcrbm);
  GeneratorOptions options;
  options.style.assign(model->num_styles(), 0.0f);
  options.style[model->FindStyle("march")] = 0.5f;
  options.style[model->FindStyle("quickwalk")] = 0.5f;
  options.seed_clip = "march";
  options.gibbs_iterations = 30;
  auto generator = Generator::Create(model, options);
  if (!generator.ok() || model->foot_contact == nullptr) {
    state.SkipWithError("no generator or no foot-contact calibration");
    return;
  }
  constexpr int kFrames = 150;
  std::vector<std::vector<double>> clip(kFrames);
  GeneratedFrame frame;
  for (auto& row : clip) {
    (*generator)->Step(&frame);
    row = frame.pose;
  }
  FootContactOptions cleanup_options;
  cleanup_options.hold_planted_feet = state.range(0) != 0;
  cleanup_options.smooth_pose = state.range(1) != 0;
  FootContactCleanup cleanup(model->skeleton, *model->foot_contact,
                             cleanup_options);
  // steer: a goal far to the side, so every frame turns toward it.
  LocomotionGoal goal;
  goal.kind = LocomotionGoal::Kind::kWalkTo;
  goal.x = 100;
  goal.z = -100;
  if (state.range(2) != 0) cleanup.SetGoal(goal);
  std::vector<double> row;
  int t = 0;
  for (auto _ : state) {
    if (t == kFrames) {
      t = 0;
      cleanup.Reset();
      if (state.range(2) != 0) cleanup.SetGoal(goal);
    }
    row = clip[t++];
    cleanup.Apply(row.data());
    benchmark::DoNotOptimize(row.data());
  }
  state.counters["frames/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FootContactCleanup)
    ->Args({0, 0, 0})
    ->Args({0, 1, 0})
    ->Args({0, 1, 1})
    ->Args({1, 1, 0})
    ->ArgNames({"hold_feet", "smooth", "steer"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace stylemotion

BENCHMARK_MAIN();
