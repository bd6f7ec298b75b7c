#include "models/math/packed_weights.h"

namespace stylemotion {

size_t PackedFcrbmWeights::bytes() const {
  size_t total = 0;
  for (const PackedMatrix* m :
       {&visible_factors, &hidden_factors_t, &hidden_factors,
        &visible_factors_t, &past_factors_a, &past_factors_b,
        &visible_factors_a_t, &hidden_factors_b_t}) {
    total += m->bytes();
  }
  for (const auto* set : {&collapsed, &collapsed_t}) {
    for (const PackedMatrix& m : *set) total += m.bytes();
  }
  return total;
}

std::shared_ptr<const PackedFcrbmWeights> PackFcrbmWeights(
    const FcrbmWeights& w, const InteractionCache* cache) {
  auto packed = std::make_shared<PackedFcrbmWeights>();
  packed->visible_factors = PackedMatrix(w.visible_factors);
  packed->hidden_factors_t = PackedMatrix(w.hidden_factors.transpose());
  packed->hidden_factors = PackedMatrix(w.hidden_factors);
  packed->visible_factors_t = PackedMatrix(w.visible_factors.transpose());
  packed->past_factors_a = PackedMatrix(w.past_factors_a);
  packed->past_factors_b = PackedMatrix(w.past_factors_b);
  packed->visible_factors_a_t = PackedMatrix(w.visible_factors_a.transpose());
  packed->hidden_factors_b_t = PackedMatrix(w.hidden_factors_b.transpose());
  if (cache != nullptr) {
    for (const Matrix& m : cache->per_style) {
      packed->collapsed.emplace_back(m);
      packed->collapsed_t.emplace_back(m.transpose());
    }
  }
  return packed;
}

}  // namespace stylemotion
