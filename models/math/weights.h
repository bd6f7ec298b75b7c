// Plain weight structs of the three model families (docs/design/models.md
// sections 2 and 3). They hold data only; the math lives in crbm_math.h and
// fcrbm_math.h.
//
// A "past" row concatenates the n previous frames newest first:
// [v_{t-1} | v_{t-2} | ... | v_{t-n}], n * D values.
#ifndef STYLEMOTION_MODELS_MATH_WEIGHTS_H_
#define STYLEMOTION_MODELS_MATH_WEIGHTS_H_

#include "models/math/eigen_types.h"

namespace stylemotion {

// The most weights and seed-frame values a model may hold (its file's limit,
// model_file.h); training refuses sizes beyond it before it starts.
inline constexpr int64_t kMaxModelValues = int64_t{400} * 1000 * 1000;

// Conditional RBM, Gaussian visible (unit variance), binary hidden. The reduced
// CRBM has no past-to-visible links: `past_to_visible` is empty.
struct CrbmWeights {
  int order = 0;           // n
  Matrix visible_hidden;   // W: H x D
  Matrix past_to_hidden;   // B: H x (n * D)
  Matrix past_to_visible;  // A: D x (n * D), empty when reduced
  Vector visible_bias;     // a: D
  Vector hidden_bias;      // b: H

  int num_visible() const { return static_cast<int>(visible_hidden.cols()); }
  int num_hidden() const { return static_cast<int>(visible_hidden.rows()); }
  bool reduced() const { return past_to_visible.size() == 0; }
};

// Factored conditional RBM with style labels and shared feature-to-factor
// weights (Taylor & Hinton 2009, gaussianfbm_sharefeatfac.m). Labels enter only
// through the gates zeta = (label * label_features) * feature_factors.
struct FcrbmWeights {
  int order = 0;                // n
  bool binary_visible = false;  // true for the HFCRBM top layer
  Matrix visible_factors;       // Wv (visfac): D x F
  Matrix hidden_factors;        // Wh (hidfac): H x F
  Matrix
      feature_factors;  // C (featfac): Fe x F, shared by all three factor sets
  Matrix past_factors_a;     // PA (pastfacA): nD x F
  Matrix visible_factors_a;  // WA (visfacA): D x F
  Matrix past_factors_b;     // PB (pastfacB): nD x F
  Matrix hidden_factors_b;   // WB (hidfacB): H x F
  Matrix label_features;     // R (labelfeat): L x Fe
  Vector visible_bias;       // a: D
  Vector hidden_bias;        // b: H

  int num_visible() const { return static_cast<int>(visible_factors.rows()); }
  int num_hidden() const { return static_cast<int>(hidden_factors.rows()); }
  int num_factors() const { return static_cast<int>(visible_factors.cols()); }
  int num_features() const { return static_cast<int>(feature_factors.rows()); }
  int num_labels() const { return static_cast<int>(label_features.rows()); }
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MATH_WEIGHTS_H_
