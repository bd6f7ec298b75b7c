// FLOP accounting shared by the generation benchmarks.
#ifndef STYLEMOTION_TESTS_MODELS_NOTES_FLOPS_H_
#define STYLEMOTION_TESTS_MODELS_NOTES_FLOPS_H_

#include "models/model.h"

namespace stylemotion {

// Multiply-accumulates per frame by model-notes section 6 (S paths; the past
// projections counted per path as the notes do). This is the factored chain's
// work; a chain that runs collapsed (interaction_cache.h) does fewer.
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

#endif  // STYLEMOTION_TESTS_MODELS_NOTES_FLOPS_H_
