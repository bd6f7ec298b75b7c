// Runs the Gibbs chains of many sessions of one model together (issue 5,
// section 1): every path of every session is one row of preallocated batch
// matrices, so each Gibbs half-step is one matrix-matrix product over the
// whole batch instead of one matrix-vector product per path. A session hands
// in a ChainSlot (its history, path gates, RNG and settings) and gets its
// paths' final visibles back; Generator (generator.h) owns one slot, and
// BatchStepper (batch_stepper.h) steps many Generators through one ChainBatch.
//
// Per tick, for the slots given to Step():
//   1. Each slot's past window is written into one row of the past batch; the
//      past projections are one product over sessions (all paths of a session
//      share the history) and are then gated per path row.
//   2. The chains run over all rows: factored (rows may carry different gates)
//      or, when the model has collapsed interactions (interaction_cache.h) and
//      the styles present in the batch make them cheaper, one product per
//      style present, weighted per row.
//   3. Each session's RNG is consumed exactly as if it ran alone: the start
//      noise of its rows, then per iteration the Bernoulli draws of its rows,
//      row-major.
//
// How batched output relates to one session stepped alone: bit-identical.
// Every product is MultiplyPacked (packed_product.h), whose rows do not depend
// on the row count or position; the sigmoid runs in fixed chunks
// (SigmoidContiguousInPlace); every other operation is elementwise; and each
// session owns its RNG, consumed in the order of its own step. Whether a
// path's chain runs collapsed (interaction_cache.h) or factored depends only
// on its own session's paths (a session with a path of more style terms than
// collapsing pays for runs factored), never on the rest of the batch. So a
// session's frames are the same alone, in any batch, in any shard, sampled or
// mean-field (tests/models/batch_stepper_test.cc).
//
// Buffers are sized at construction (max_sessions sessions, max_rows paths in
// all); a tick takes views of the first rows and does not allocate. A Step()
// beyond the capacity grows the buffers once (an allocation, never on the
// server, whose capacity covers its session cap).
#ifndef STYLEMOTION_MODELS_GENERATE_CHAIN_BATCH_H_
#define STYLEMOTION_MODELS_GENERATE_CHAIN_BATCH_H_

#include <memory>
#include <utility>
#include <vector>

#include "absl/types/span.h"
#include "models/math/eigen_types.h"
#include "models/model/model.h"
#include "models/math/packed_weights.h"
#include "models/math/rng.h"

namespace stylemotion {

// One session's chains for one tick. The session fills the inputs (pointers
// into its own state) before ChainBatch::Step and reads `visible` after it.
struct ChainSlot {
  int gibbs_iterations = 0;
  bool mean_field = false;        // probabilities instead of sampled hiddens
  float init_noise = 0;           // start noise for Gaussian visibles
  Rng* rng = nullptr;             // consumed by the step
  int paths = 0;                  // chains: rows of `gates`
  const Matrix* gates = nullptr;  // paths x F factor gates
  // Per path, its style terms (style, weight) for collapsed interactions.
  const std::vector<std::vector<std::pair<int, float>>>* path_terms = nullptr;
  // The top layer's history: a ring of `order` rows, newest at history_head.
  const Matrix* history = nullptr;
  int history_head = 0;
  const Matrix* start = nullptr;  // 1 x V: every path's starting visible
  // Output: the paths' final visibles (paths x V), sized by the session.
  Matrix* visible = nullptr;
};

class ChainBatch {
 public:
  ChainBatch(std::shared_ptr<const StyleModel> model, int max_sessions,
             int max_rows);

  ChainBatch(const ChainBatch&) = delete;
  ChainBatch& operator=(const ChainBatch&) = delete;

  // Runs the chains of every slot (of sessions of model()); a slot appears at
  // most once. Slots with different Gibbs iteration counts run as separate
  // sub-batches.
  void Step(absl::Span<ChainSlot* const> slots);

  const StyleModel& model() const { return *model_; }
  int max_sessions() const { return max_sessions_; }
  int max_rows() const { return max_rows_; }

 private:
  void Reserve(int sessions, int rows);
  // Steps the slots order_[begin, end), which share a Gibbs count.
  void StepGroup(absl::Span<ChainSlot* const> slots, int begin, int end);
  // The slot's past window (order * V, newest first).
  void WritePast(const ChainSlot& slot, float* out) const;
  // True when a path of `terms` style terms is cheaper collapsed.
  bool Collapsible(int terms) const;
  // hidden probabilities / visible means of the first `rows` rows (the first
  // factored_rows_ factored, the rest collapsed).
  void HiddenProbabilities(int rows, const Matrix& visible);
  void VisibleMean(int rows, const Matrix& hidden);
  // Either half: out = in -> factors (gated) -> out, or collapsed, + bias,
  // then the sigmoid when asked.
  void HalfStep(int rows, const Matrix& in, const PackedMatrix& in_to_factors,
                const PackedMatrix& factors_to_out,
                const std::vector<PackedMatrix>& collapsed, const Matrix& bias,
                bool sigmoid, Matrix* out);
  // out.row(r) = sum over styles s of w_s(r) * (in.row(r) * M_s) for r in
  // [first_row, end_row), with per_style[s] the packed M_s or M_s^T.
  void CollapsedProduct(int first_row, int end_row, const Matrix& in,
                        const std::vector<PackedMatrix>& per_style,
                        Matrix* out);

  std::shared_ptr<const StyleModel> model_;
  const FcrbmWeights& top_;
  std::shared_ptr<const PackedFcrbmWeights> packed_;
  int max_sessions_ = 0, max_rows_ = 0;

  // Per tick.
  std::vector<int> order_;  // session indices sorted by Gibbs count
  std::vector<int> row_begin_, row_count_;  // per session of the group
  std::vector<char> session_factored_;      // per session of the group
  int factored_rows_ = 0;  // rows [0, factored_rows_) run factored
  // Batch matrices: sessions x ... or rows x ...; views of the first rows.
  Matrix past_;          // sessions x (order * V), newest first
  Matrix alpha_, beta_;  // sessions x F
  Matrix gates_;         // rows x F
  Matrix gated_alpha_, gated_beta_, factor_;  // rows x F
  Matrix visible_bias_, visible_;             // rows x V
  Matrix hidden_bias_, hidden_, probs_;       // rows x H
  // Collapsed products: one style's rows gathered, and their results.
  Matrix gather_in_, gather_out_;  // rows x max(V, H)
  std::vector<int> gather_rows_;   // row of each gathered row
  std::vector<char> row_started_;  // per row: has a first term been written
  Matrix style_weight_;  // styles x rows: w_s of each row (0 when absent)
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_GENERATE_CHAIN_BATCH_H_
