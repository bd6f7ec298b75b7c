// Runs the Gibbs chains of many sessions of one model as one batch: each path
// of each session is a row, so every Gibbs half-step is one matrix product. A
// session hands in a ChainSlot (history, gates, RNG, settings) and reads its
// paths' final visibles back; Generator owns one slot and BatchStepper
// (batch_stepper.h) steps many Generators through one ChainBatch. A session's
// frames are bit-identical alone and in any batch; buffers are sized once and
// a tick does not allocate. How, and why it is exact: docs/design/batching.md.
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
