// Per-step cost of BatchStepper against batch size (issue 5, section 3): one
// iteration steps `batch` sessions of one mode together. Counters: notes FLOPs
// (benchmark_util.h) per second, and their ratio to this machine's
// single-precision GEMM peak, measured in the same run at the models' chain
// shapes: the best of Eigen's GEMM and the generator's packed kernel
// (packed_product.h), which is the faster of the two here (BM_Gemm/eigen and
// BM_Gemm/packed below show each shape).
//
//   build/tests/models/batch_benchmark --benchmark_counters_tabular=true
//
// Runs on one thread (Eigen::setNbThreads(1)), as the server does.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "models/generate/batch_stepper.h"
#include "models/generate/generator.h"
#include "models/io/model_file.h"
#include "models/math/packed_product.h"
#include "tests/models/benchmark_util.h"

namespace stylemotion {
namespace {

// Chain shapes (rows x k) * (k x cols) at 128 rows: HFCRBM factored halves and
// FCRBM factored halves.
struct Shape {
  int rows, k, cols;
};
constexpr Shape kShapes[] = {
    {128, 360, 200}, {128, 200, 360}, {128, 62, 200}, {128, 200, 600}};

double GemmGflops(const Shape& s, double seconds, bool packed) {
  Matrix a = Matrix::Random(s.rows, s.k), b = Matrix::Random(s.k, s.cols);
  Matrix c(s.rows, s.cols);
  const PackedMatrix packed_b(b);
  const double flops = 2.0 * s.rows * s.k * s.cols;
  double best = 0;
  for (int rep = 0; rep < 3; ++rep) {
    int64_t n = 0;
    // CPU time of this thread, as Google Benchmark's rate counters use.
    auto cpu_seconds = [] {
      timespec t;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
      return t.tv_sec + 1e-9 * t.tv_nsec;
    };
    const double start = cpu_seconds();
    double elapsed = 0;
    do {
      if (packed) {
        MultiplyPacked(a, packed_b, c);
      } else {
        c.noalias() = a * b;
      }
      benchmark::DoNotOptimize(c.data());
      ++n;
      elapsed = cpu_seconds() - start;
    } while (elapsed < seconds / 3);
    best = std::max(best, flops * n / elapsed / 1e9);
  }
  return best;
}

// This machine's single-thread SGEMM peak at the chain shapes, measured once:
// the best of Eigen and the packed kernel.
double GemmPeakGflops() {
  static const double peak = [] {
    double best = 0;
    for (const Shape& s : kShapes) {
      for (bool packed : {false, true})
        best = std::max(best, GemmGflops(s, 0.3, packed));
    }
    return best;
  }();
  return peak;
}

// The chain products through Eigen's GEMM or, with `packed`, the generator's
// kernel with the weights packed once (packed_product.h).
void BM_Gemm(benchmark::State& state, bool packed) {
  const Shape s{static_cast<int>(state.range(0)),
                static_cast<int>(state.range(1)),
                static_cast<int>(state.range(2))};
  Matrix a = Matrix::Random(s.rows, s.k), b = Matrix::Random(s.k, s.cols);
  Matrix c(s.rows, s.cols);
  const PackedMatrix packed_b(b);
  for (auto _ : state) {
    if (packed) {
      MultiplyPacked(a, packed_b, c);
    } else {
      c.noalias() = a * b;
    }
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP/s"] =
      benchmark::Counter(2.0 * s.rows * s.k * s.cols * state.iterations() / 1e9,
                         benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_Gemm, eigen, false)
    ->Args({128, 360, 200})
    ->Args({128, 200, 360})
    ->Args({128, 62, 200})
    ->Args({128, 200, 600})
    ->ArgNames({"m", "k", "n"});
BENCHMARK_CAPTURE(BM_Gemm, packed, true)
    ->Args({128, 360, 200})
    ->Args({128, 200, 360})
    ->Args({128, 62, 200})
    ->Args({128, 200, 600})
    ->Args({32, 360, 200})
    ->Args({2, 360, 200})
    ->ArgNames({"m", "k", "n"});

// range(0) = sessions in the batch; every session has 2 styles (50/50 march +
// quickwalk): 2 paths in multi-path mode, 1 fractional label otherwise.
void BM_BatchStep(benchmark::State& state, ModelKind kind,
                  InterpolationMode mode) {
  const auto model = LoadDefaultModel(kind);
  const int sessions = static_cast<int>(state.range(0));
  const int styles = 2;
  std::vector<std::unique_ptr<Generator>> owned;
  std::vector<Generator*> generators;
  for (int i = 0; i < sessions; ++i) {
    GeneratorOptions options;
    options.mode = mode;
    options.style.assign(model->num_styles(), 0.0f);
    for (int s = 0; s < styles; ++s) options.style[s] = 1.0f / styles;
    options.seed_clip = model->style_names[i % styles];
    options.seed_offset = i % 7;
    options.rng_seed = 100 + i;
    auto generator = Generator::Create(model, options);
    if (!generator.ok()) {
      state.SkipWithError(std::string(generator.status().message()).c_str());
      return;
    }
    generators.push_back(generator->get());
    owned.push_back(*std::move(generator));
  }
  std::vector<GeneratedFrame> frames(sessions);
  std::vector<GeneratedFrame*> out;
  for (auto& f : frames) out.push_back(&f);
  const int paths = mode == InterpolationMode::kMultiPath ? styles : 1;
  BatchStepper stepper(model, sessions, sessions * paths);
  stepper.Step(generators, out);  // warm-up: path gates built, buffers touched
  const double peak = GemmPeakGflops();
  for (auto _ : state) {
    stepper.Step(generators, out);
    benchmark::DoNotOptimize(frames.back().pose.data());
  }
  const double flops =
      2 *
      NotesMacsPerFrame(*model, paths,
                        model->defaults.gibbs_iterations.value()) *
      sessions;
  state.counters["rows"] = sessions * paths;
  state.counters["MFLOP/step"] = flops / 1e6;
  state.counters["GFLOP/s"] = benchmark::Counter(
      flops * state.iterations() / 1e9, benchmark::Counter::kIsRate);
  state.counters["peak"] = peak;
  state.counters["of_peak"] = benchmark::Counter(
      flops * state.iterations() / 1e9 / peak, benchmark::Counter::kIsRate);
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(sessions) * state.iterations(),
                         benchmark::Counter::kIsRate);
}

#define STYLEMOTION_BATCH_BENCHMARK(name, kind, mode) \
  BENCHMARK_CAPTURE(BM_BatchStep, name, kind, mode)   \
      ->ArgNames({"batch"})                           \
      ->Arg(1)                                        \
      ->Arg(8)                                        \
      ->Arg(32)                                       \
      ->Arg(128)                                      \
      ->Unit(benchmark::kMillisecond)

STYLEMOTION_BATCH_BENCHMARK(hfcrbm_multipath, ModelKind::kHfcrbm,
                            InterpolationMode::kMultiPath);
STYLEMOTION_BATCH_BENCHMARK(hfcrbm_label, ModelKind::kHfcrbm,
                            InterpolationMode::kStyleLabel);
STYLEMOTION_BATCH_BENCHMARK(fcrbm_multipath, ModelKind::kFcrbm,
                            InterpolationMode::kMultiPath);
STYLEMOTION_BATCH_BENCHMARK(fcrbm_label, ModelKind::kFcrbm,
                            InterpolationMode::kStyleLabel);

}  // namespace
}  // namespace stylemotion

int main(int argc, char** argv) {
  Eigen::setNbThreads(1);  // one core, as the server runs generation
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
