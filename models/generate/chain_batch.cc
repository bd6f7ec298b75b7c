#include "models/generate/chain_batch.h"

#include <algorithm>
#include <cassert>
#include <utility>

#include "models/math/activation.h"
#include "models/math/packed_product.h"

namespace stylemotion {

ChainBatch::ChainBatch(std::shared_ptr<const StyleModel> model,
                       int max_sessions, int max_rows)
    : model_(std::move(model)), top_(model_->fcrbm) {
  // Models built in code rather than loaded (tests) may lack the packed
  // weights, or have had their interaction cache replaced: pack our own.
  const InteractionCache* cache = model_->interaction_cache.get();
  packed_ = model_->packed_fcrbm;
  if (packed_ == nullptr ||
      packed_->collapsed.size() != (cache ? cache->per_style.size() : 0)) {
    packed_ = PackFcrbmWeights(top_, cache);
  }
  Reserve(std::max(max_sessions, 1), std::max(max_rows, 1));
}

void ChainBatch::Reserve(int sessions, int rows) {
  if (sessions > max_sessions_) {
    max_sessions_ = sessions;
    const int f = top_.num_factors();
    past_.resize(sessions, top_.order * top_.num_visible());
    alpha_.resize(sessions, f);
    beta_.resize(sessions, f);
    order_.reserve(sessions);
    row_begin_.resize(sessions);
    row_count_.resize(sessions);
    session_factored_.resize(sessions);
  }
  if (rows > max_rows_) {
    max_rows_ = rows;
    const int v = top_.num_visible(), h = top_.num_hidden(),
              f = top_.num_factors();
    gates_.resize(rows, f);
    gated_alpha_.resize(rows, f);
    gated_beta_.resize(rows, f);
    factor_.resize(rows, f);
    visible_bias_.resize(rows, v);
    visible_.resize(rows, v);
    hidden_bias_.resize(rows, h);
    hidden_.resize(rows, h);
    probs_.resize(rows, h);
    if (!packed_->collapsed.empty()) {
      gather_in_.resize(rows, std::max(v, h));
      gather_out_.resize(rows, std::max(v, h));
    }
    gather_rows_.resize(rows);
    row_started_.resize(rows);
    style_weight_.resize(model_->num_styles(), rows);
  }
}

void ChainBatch::Step(absl::Span<ChainSlot* const> slots) {
  const int n = static_cast<int>(slots.size());
  if (n == 0) return;
  Reserve(n, 1);
  order_.resize(n);
  for (int i = 0; i < n; ++i) order_[i] = i;
  // Insertion sort by Gibbs count: stable, allocation-free, and linear in the
  // usual case where every session uses the model's default.
  auto gibbs = [&](int i) { return slots[i]->gibbs_iterations; };
  for (int i = 1; i < n; ++i) {
    const int key = order_[i];
    int j = i - 1;
    while (j >= 0 && gibbs(order_[j]) > gibbs(key)) {
      order_[j + 1] = order_[j];
      --j;
    }
    order_[j + 1] = key;
  }
  for (int begin = 0; begin < n;) {
    int end = begin + 1;
    while (end < n && gibbs(order_[end]) == gibbs(order_[begin])) ++end;
    StepGroup(slots, begin, end);
    begin = end;
  }
}

void ChainBatch::WritePast(const ChainSlot& slot, float* out) const {
  const int order = top_.order, width = top_.num_visible();
  for (int k = 0; k < order; ++k) {
    const int slot_row = (slot.history_head - k + order) % order;
    std::copy_n(slot.history->row(slot_row).data(), width, out + k * width);
  }
}

void ChainBatch::StepGroup(absl::Span<ChainSlot* const> slots, int begin,
                           int end) {
  const int sessions = end - begin;

  // 1. Paths and past windows. Sessions with a factored path take the first
  // rows, so each form runs over one contiguous range.
  int rows = 0;
  for (int j = 0; j < sessions; ++j) {
    const ChainSlot& g = *slots[order_[begin + j]];
    row_count_[j] = g.paths;
    rows += row_count_[j];
    session_factored_[j] = 0;
    for (const auto& terms : *g.path_terms)
      session_factored_[j] |= !Collapsible(static_cast<int>(terms.size()));
  }
  Reserve(sessions, rows);
  int next_row = 0;
  for (const char factored : {1, 0}) {
    for (int j = 0; j < sessions; ++j) {
      if (session_factored_[j] != factored) continue;
      row_begin_[j] = next_row;
      next_row += row_count_[j];
    }
    if (factored) factored_rows_ = next_row;
  }
  for (int j = 0; j < sessions; ++j)
    WritePast(*slots[order_[begin + j]], past_.row(j).data());

  // 2. Past projections per session, gated per path row; dynamic biases.
  MultiplyPacked(past_.topRows(sessions), packed_->past_factors_a,
                 alpha_.topRows(sessions));
  MultiplyPacked(past_.topRows(sessions), packed_->past_factors_b,
                 beta_.topRows(sessions));
  style_weight_.leftCols(rows).setZero();
  for (int j = 0; j < sessions; ++j) {
    const ChainSlot& g = *slots[order_[begin + j]];
    for (int p = 0; p < row_count_[j]; ++p) {
      const int r = row_begin_[j] + p;
      gates_.row(r) = g.gates->row(p);
      gated_alpha_.row(r) = alpha_.row(j).cwiseProduct(gates_.row(r));
      gated_beta_.row(r) = beta_.row(j).cwiseProduct(gates_.row(r));
      for (const auto& [style, weight] : (*g.path_terms)[p])
        style_weight_(style, r) = weight;
    }
  }
  MultiplyPacked(gated_alpha_.topRows(rows), packed_->visible_factors_a_t,
                 visible_bias_.topRows(rows));
  visible_bias_.topRows(rows).rowwise() += top_.visible_bias.transpose();
  MultiplyPacked(gated_beta_.topRows(rows), packed_->hidden_factors_b_t,
                 hidden_bias_.topRows(rows));
  hidden_bias_.topRows(rows).rowwise() += top_.hidden_bias.transpose();

  // 3. Chains. Every path starts at its session's previous frame (plus noise
  // for Gaussian visibles, as gen_sharefeatfac.m).
  bool any_sampled = false;
  for (int j = 0; j < sessions; ++j) {
    ChainSlot& g = *slots[order_[begin + j]];
    auto block = visible_.middleRows(row_begin_[j], row_count_[j]);
    block.rowwise() = g.start->row(0);
    if (!top_.binary_visible && g.init_noise > 0)
      g.rng->AddNormalNoise(block, g.init_noise);
    any_sampled |= !g.mean_field;
  }
  const int iterations = slots[order_[begin]]->gibbs_iterations;
  for (int k = 0; k < iterations; ++k) {
    HiddenProbabilities(rows, visible_);
    if (!any_sampled) {
      VisibleMean(rows, probs_);
      continue;
    }
    hidden_.topRows(rows) = probs_.topRows(rows);
    for (int j = 0; j < sessions; ++j) {
      ChainSlot& g = *slots[order_[begin + j]];
      if (g.mean_field) continue;
      auto block = hidden_.middleRows(row_begin_[j], row_count_[j]);
      g.rng->SampleBernoulliInPlace(block);
    }
    VisibleMean(rows, hidden_);
  }
  // The final visible is the mean given the last probabilities ("otherwise
  // very noisy").
  VisibleMean(rows, probs_);

  // 4. Each slot's rows of the final visibles.
  for (int j = 0; j < sessions; ++j) {
    *slots[order_[begin + j]]->visible =
        visible_.middleRows(row_begin_[j], row_count_[j]);
  }
}

bool ChainBatch::Collapsible(int terms) const {
  // Collapsed interactions cost one D x H product per style term of a path,
  // factored ones F (D + H).
  const double v = top_.num_visible(), h = top_.num_hidden(),
               f = top_.num_factors();
  return !packed_->collapsed.empty() && terms * v * h < f * (v + h);
}

void ChainBatch::HiddenProbabilities(int rows, const Matrix& visible) {
  HalfStep(rows, visible, packed_->visible_factors, packed_->hidden_factors_t,
           packed_->collapsed, hidden_bias_,
           /*sigmoid=*/true, &probs_);
}

void ChainBatch::VisibleMean(int rows, const Matrix& hidden) {
  HalfStep(rows, hidden, packed_->hidden_factors, packed_->visible_factors_t,
           packed_->collapsed_t, visible_bias_, top_.binary_visible, &visible_);
}

void ChainBatch::HalfStep(int rows, const Matrix& in,
                          const PackedMatrix& in_to_factors,
                          const PackedMatrix& factors_to_out,
                          const std::vector<PackedMatrix>& collapsed,
                          const Matrix& bias, bool sigmoid, Matrix* out) {
  const int nf = factored_rows_;
  if (nf > 0) {
    auto factor = factor_.topRows(nf);
    MultiplyPacked(in.topRows(nf), in_to_factors, factor);
    factor.array() *= gates_.topRows(nf).array();
    MultiplyPacked(factor, factors_to_out, out->topRows(nf));
  }
  if (rows > nf) CollapsedProduct(nf, rows, in, collapsed, out);
  out->topRows(rows) += bias.topRows(rows);
  if (sigmoid) {
    SigmoidContiguousInPlace(out->data(),
                             static_cast<size_t>(rows) * out->cols());
  }
}

void ChainBatch::CollapsedProduct(int first_row, int end_row, const Matrix& in,
                                  const std::vector<PackedMatrix>& per_style,
                                  Matrix* out) {
  // For each style, gather the rows that use it, multiply them by its
  // interaction, and add the weighted result to those rows: every row does
  // only its own terms, in style order, whatever else is in the batch.
  const int styles = static_cast<int>(per_style.size());
  std::fill(row_started_.begin() + first_row, row_started_.begin() + end_row,
            0);
  for (int s = 0; s < styles; ++s) {
    const PackedMatrix& m = per_style[s];
    int count = 0;
    for (int r = first_row; r < end_row; ++r) {
      if (style_weight_(s, r) == 0) continue;
      std::copy_n(in.row(r).data(), m.inner_size(),
                  gather_in_.row(count).data());
      gather_rows_[count++] = r;
    }
    if (count == 0) continue;
    MultiplyPacked(count, gather_in_.data(),
                   static_cast<int>(gather_in_.cols()), m, gather_out_.data(),
                   static_cast<int>(gather_out_.cols()));
    const int cols = m.cols();
    for (int i = 0; i < count; ++i) {
      const int r = gather_rows_[i];
      const float weight = style_weight_(s, r);
      const float* product = gather_out_.row(i).data();
      float* result = out->row(r).data();
      // Plain loops: the compiler fuses (or not) the same way for every
      // element, where Eigen's packet and scalar paths might differ.
      if (!row_started_[r]) {
        for (int c = 0; c < cols; ++c) result[c] = weight * product[c];
        row_started_[r] = 1;
      } else {
        for (int c = 0; c < cols; ++c) result[c] += weight * product[c];
      }
    }
  }
}

}  // namespace stylemotion
