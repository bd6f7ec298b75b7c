// Collapsed style interactions of an FCRBM layer. With the label fixed, the
// factored three-way term ((v Wv) . zeta) Wh^T is v M with M = Wv diag(zeta)
// Wh^T (D x H). When D is small next to F (the one-layer FCRBM: D = 62, F =
// 200, H = 600), M costs 3.6x fewer multiply-adds per Gibbs half-step than the
// factors. M is linear in zeta, so a fractional label's M is the weighted sum
// of the one-hot ones, and one matrix per style, shared by every session of the
// model, serves every mode.
#ifndef STYLEMOTION_MODELS_MATH_INTERACTION_CACHE_H_
#define STYLEMOTION_MODELS_MATH_INTERACTION_CACHE_H_

#include <memory>
#include <vector>

#include "models/math/eigen_types.h"
#include "models/math/weights.h"

namespace stylemotion {

struct InteractionCache {
  std::vector<Matrix>
      per_style;  // M_s = Wv diag(zeta_s) Wh^T, one D x H per style
};

// True when a one-hot chain does at most half the work collapsed: 2 D H <= F (D
// + H).
bool CollapsingPays(const FcrbmWeights& w);

// Builds the cache of `w` (L matrices of D x H).
std::shared_ptr<const InteractionCache> BuildInteractionCache(
    const FcrbmWeights& w);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_INTERACTION_CACHE_H_
