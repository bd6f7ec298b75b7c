// Shared by the generation benchmarks: loading the default models and
// docs/design/models.md FLOP accounting.
#ifndef STYLEMOTION_TESTS_MODELS_BENCHMARK_UTIL_H_
#define STYLEMOTION_TESTS_MODELS_BENCHMARK_UTIL_H_

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "models/io/model_file.h"
#include "models/model/model.h"

namespace stylemotion {

// STYLEMOTION_MODELS_DIR, else the source tree's models/trained.
inline std::string BenchmarkModelsDir() {
  if (const char* dir = std::getenv("STYLEMOTION_MODELS_DIR")) return dir;
  if (const char* src = std::getenv("STYLEMOTION_SOURCE_DIR")) {
    return std::string(src) + "/models/trained";
  }
  return STYLEMOTION_DEFAULT_MODELS_DIR;
}

// The default model of `kind`, loaded once; exits with the loader's message if
// absent.
inline std::shared_ptr<const StyleModel> LoadDefaultModel(ModelKind kind) {
  static std::shared_ptr<const StyleModel> models[2];
  auto& slot = models[kind == ModelKind::kHfcrbm];
  if (slot != nullptr) return slot;
  const std::string path = BenchmarkModelsDir() + (kind == ModelKind::kHfcrbm
                                                       ? "/default_hfcrbm.smm"
                                                       : "/default_fcrbm.smm");
  absl::StatusOr<StyleModel> model = ReadModelFile(path);
  if (!model.ok()) {
    std::fprintf(stderr, "%s\n", std::string(model.status().message()).c_str());
    std::exit(1);
  }
  slot = std::make_shared<const StyleModel>(*std::move(model));
  return slot;
}

// Multiply-accumulates per frame by docs/design/models.md section 6 (S paths;
// the past projections counted per path as the notes do). This is the factored
// chain's work; a chain that runs collapsed (interaction_cache.h) does fewer.
inline double NotesMacsPerFrame(const StyleModel& m, int paths, int gibbs) {
  const FcrbmWeights& w = m.fcrbm;
  const double n = w.order, v = w.num_visible(), h = w.num_hidden(),
               f = w.num_factors();
  const double fe = w.num_features(), l = w.num_labels();
  const double fcrbm =
      2 * n * v * f + (2.0 * gibbs + 2) * f * (v + h) + fe * f + l * fe;
  if (m.kind == ModelKind::kFcrbm) return paths * fcrbm;
  const double d = m.bottom.num_visible();
  return paths * fcrbm + (paths > 1 ? paths * v : 0) + d * v;
}

}  // namespace stylemotion

#endif  // STYLEMOTION_TESTS_MODELS_BENCHMARK_UTIL_H_
