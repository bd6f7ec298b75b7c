// Steps many Generators of one model together (issue 5, section 1): every path
// of every session is one row of preallocated batch matrices, so each Gibbs
// half-step is one matrix-matrix product over the whole batch instead of one
// matrix-vector product per path.
//
// Per tick, for the sessions given to Step():
//   1. Each Generator brings its paths up to date (its per-path style gates
//      are cached while the style is constant) and writes its past window into
//      one row of the past batch; the past projections are one product over
//      sessions (all paths of a session share the history) and are then gated
//      per path row.
//   2. The chains run over all rows: factored (rows may carry different gates)
//      or, when the model has collapsed interactions (interaction_cache.h) and
//      the styles present in the batch make them cheaper, one product per
//      style present, weighted per row.
//   3. Each session's RNG is consumed exactly as its own Generator::Step
//      consumes it: the start noise of its rows, then per iteration the
//      Bernoulli draws of its rows, row-major.
//   4. Each Generator finishes its own step (blend, history, decode, root).
// Generator::Step is this with a batch of one, so there is one implementation.
//
// How batched output relates to one session stepped alone. Eigen's products
// round differently with the number of rows (GEMM kernels block and order the
// k-sums by problem size, and MultiplyIntoRows switches from per-row GEMV to
// GEMM above kMaxRowsForGemv), so a row's result depends on the batch it is in
// by a few ulps; bit-identity across batch sizes is not available from Eigen.
// What holds:
//   - With mean_field = true, a session's frames in any batch agree with the
//     session alone to float rounding amplified by the chain; measured max
//     abs difference in the normalised features over 20 frames is in
//     tests/models/batch_stepper_test.cc (bound asserted: 1e-5).
//   - With sampling, a 1-ulp difference can flip a Bernoulli draw and the
//     trajectories diverge, but a session stepped in batches of the same
//     composition (same sessions, same order, same paths) is bit-identical
//     run to run: the products are deterministic for given shapes and every
//     session has its own RNG stream.
//   - The collapsed/factored choice depends on the styles present in the
//     batch; the two forms agree to about 1e-4 relative (generator_test.cc).
//
// Buffers are sized at construction (max_sessions sessions, max_rows paths in
// all); a tick takes views of the first rows and does not allocate. A Step()
// beyond the capacity grows the buffers once (an allocation, never on the
// server, whose capacity covers its session cap).
#ifndef STYLEMOTION_MODELS_BATCH_STEPPER_H_
#define STYLEMOTION_MODELS_BATCH_STEPPER_H_

#include <memory>
#include <vector>

#include "absl/types/span.h"
#include "models/eigen_types.h"
#include "models/generator.h"
#include "models/model.h"

namespace stylemotion {

class BatchStepper {
 public:
  BatchStepper(std::shared_ptr<const StyleModel> model,
               int max_sessions,
               int max_rows);

  BatchStepper(const BatchStepper&) = delete;
  BatchStepper& operator=(const BatchStepper&) = delete;

  // Steps generators[i] into *frames[i]. Every generator must run model();
  // a generator appears at most once. Sessions with different Gibbs iteration
  // counts run as separate sub-batches.
  void Step(absl::Span<Generator* const> generators,
            absl::Span<GeneratedFrame* const> frames);

  const StyleModel& model() const { return *model_; }
  int max_sessions() const { return max_sessions_; }
  int max_rows() const { return max_rows_; }

 private:
  void Reserve(int sessions, int rows);
  // Steps the sessions order_[begin, end), which share a Gibbs count.
  void StepGroup(absl::Span<Generator* const> generators,
                 absl::Span<GeneratedFrame* const> frames,
                 int begin,
                 int end);
  // hidden probabilities / visible means of the first `rows` rows.
  void HiddenProbabilities(int rows, const Matrix& visible);
  void VisibleMean(int rows, const Matrix& hidden);
  // out = sum over styles s of w_s(row) * (in.row * M_s), or M_s^T.
  void CollapsedProduct(int rows,
                        const Matrix& in,
                        bool transpose,
                        Matrix* out);

  std::shared_ptr<const StyleModel> model_;
  const FcrbmWeights& top_;
  int max_sessions_ = 0, max_rows_ = 0;

  // Per tick.
  bool collapsed_ = false;
  std::vector<int> order_;  // session indices sorted by Gibbs count
  std::vector<int> row_begin_, row_count_;  // per session of the group
  std::vector<char> style_used_;            // per style
  // Batch matrices: sessions x ... or rows x ...; views of the first rows.
  Matrix past_;          // sessions x (order * V), newest first
  Matrix alpha_, beta_;  // sessions x F
  Matrix gates_;         // rows x F
  Matrix gated_alpha_, gated_beta_, factor_;  // rows x F
  Matrix visible_bias_, visible_;             // rows x V
  Matrix hidden_bias_, hidden_, probs_;       // rows x H
  Matrix product_;       // rows x max(V, H), one style's collapsed product
  Matrix style_weight_;  // styles x rows: w_s of each row (0 when absent)
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_BATCH_STEPPER_H_
