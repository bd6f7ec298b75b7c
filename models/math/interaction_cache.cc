#include "models/math/interaction_cache.h"

namespace stylemotion {

bool CollapsingPays(const FcrbmWeights& w) {
  const double d = w.num_visible(), h = w.num_hidden(), f = w.num_factors();
  return 2 * d * h <= f * (d + h);
}

std::shared_ptr<const InteractionCache> BuildInteractionCache(
    const FcrbmWeights& w) {
  auto cache = std::make_shared<InteractionCache>();
  const Matrix gates = w.label_features * w.feature_factors;  // L x F
  for (int s = 0; s < w.num_labels(); ++s) {
    const Matrix gated =
        w.visible_factors * gates.row(s).asDiagonal();                 // D x F
    cache->per_style.push_back(gated * w.hidden_factors.transpose());  // D x H
  }
  return cache;
}

}  // namespace stylemotion
