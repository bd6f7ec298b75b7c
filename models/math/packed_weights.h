// The generation chain's weights of an FCRBM layer, packed once per loaded
// model for MultiplyPacked (packed_product.h) and shared by every session and
// every BatchStepper of the model. Derived at load time, never stored in the
// file; about the size of the layer's weights again.
#ifndef STYLEMOTION_MODELS_MATH_PACKED_WEIGHTS_H_
#define STYLEMOTION_MODELS_MATH_PACKED_WEIGHTS_H_

#include <memory>
#include <vector>

#include "models/math/interaction_cache.h"
#include "models/math/packed_product.h"
#include "models/math/weights.h"

namespace stylemotion {

struct PackedFcrbmWeights {
  // Gibbs half-steps, factored: v Wv, (.) Wh^T, h Wh, (.) Wv^T.
  PackedMatrix visible_factors;    // D x F
  PackedMatrix hidden_factors_t;   // F x H
  PackedMatrix hidden_factors;     // H x F
  PackedMatrix visible_factors_t;  // F x D
  // Once per frame: past projections and dynamic biases.
  PackedMatrix past_factors_a, past_factors_b;  // nD x F
  PackedMatrix visible_factors_a_t;             // F x D
  PackedMatrix hidden_factors_b_t;              // F x H
  // Collapsed interactions (interaction_cache.h), when the model has them:
  // M_s (D x H) and M_s^T (H x D) per style.
  std::vector<PackedMatrix> collapsed, collapsed_t;

  size_t bytes() const;
};

// Packs `w`, and `cache`'s matrices when it is not null.
std::shared_ptr<const PackedFcrbmWeights> PackFcrbmWeights(
    const FcrbmWeights& w, const InteractionCache* cache);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_PACKED_WEIGHTS_H_
