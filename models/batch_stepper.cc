#include "models/batch_stepper.h"

#include <algorithm>
#include <cassert>
#include <utility>

#include "models/activation.h"
#include "models/batch_product.h"

namespace stylemotion {

BatchStepper::BatchStepper(std::shared_ptr<const StyleModel> model,
                           int max_sessions,
                           int max_rows)
    : model_(std::move(model)), top_(model_->fcrbm) {
  style_used_.assign(model_->num_styles(), 0);
  Reserve(std::max(max_sessions, 1), std::max(max_rows, 1));
}

void BatchStepper::Reserve(int sessions, int rows) {
  if (sessions > max_sessions_) {
    max_sessions_ = sessions;
    const int f = top_.num_factors();
    past_.resize(sessions, top_.order * top_.num_visible());
    alpha_.resize(sessions, f);
    beta_.resize(sessions, f);
    order_.reserve(sessions);
    row_begin_.resize(sessions);
    row_count_.resize(sessions);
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
    product_.resize(rows, std::max(v, h));
    style_weight_.resize(model_->num_styles(), rows);
  }
}

void BatchStepper::Step(absl::Span<Generator* const> generators,
                        absl::Span<GeneratedFrame* const> frames) {
  assert(generators.size() == frames.size());
  const int n = static_cast<int>(generators.size());
  if (n == 0) return;
  Reserve(n, 1);
  order_.resize(n);
  for (int i = 0; i < n; ++i) {
    assert(&generators[i]->model() == model_.get());
    order_[i] = i;
  }
  // Insertion sort by Gibbs count: stable, allocation-free, and linear in the
  // usual case where every session uses the model's default.
  auto gibbs = [&](int i) { return generators[i]->gibbs_iterations_; };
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
    StepGroup(generators, frames, begin, end);
    begin = end;
  }
}

void BatchStepper::StepGroup(absl::Span<Generator* const> generators,
                             absl::Span<GeneratedFrame* const> frames,
                             int begin,
                             int end) {
  const int sessions = end - begin;
  const int v = top_.num_visible(), h = top_.num_hidden(),
            f = top_.num_factors();
  const int styles = model_->num_styles();

  // 1. Paths and past windows.
  int rows = 0;
  for (int j = 0; j < sessions; ++j) {
    const int i = order_[begin + j];
    row_begin_[j] = rows;
    row_count_[j] = generators[i]->PrepareStep(frames[i]);
    rows += row_count_[j];
  }
  Reserve(sessions, rows);
  for (int j = 0; j < sessions; ++j)
    generators[order_[begin + j]]->WritePast(past_.row(j).data());

  // 2. Past projections per session, gated per path row; dynamic biases.
  MultiplyIntoRows(
      past_.topRows(sessions), top_.past_factors_a, alpha_.topRows(sessions));
  MultiplyIntoRows(
      past_.topRows(sessions), top_.past_factors_b, beta_.topRows(sessions));
  style_weight_.leftCols(rows).setZero();
  std::fill(style_used_.begin(), style_used_.end(), 0);
  for (int j = 0; j < sessions; ++j) {
    const Generator& g = *generators[order_[begin + j]];
    for (int p = 0; p < row_count_[j]; ++p) {
      const int r = row_begin_[j] + p;
      gates_.row(r) = g.gates_.row(p);
      gated_alpha_.row(r) = alpha_.row(j).cwiseProduct(gates_.row(r));
      gated_beta_.row(r) = beta_.row(j).cwiseProduct(gates_.row(r));
      for (const auto& [style, weight] : g.path_terms_[p]) {
        style_weight_(style, r) = weight;
        style_used_[style] = 1;
      }
    }
  }
  MultiplyIntoRows(gated_alpha_.topRows(rows),
                   top_.visible_factors_a.transpose(),
                   visible_bias_.topRows(rows));
  visible_bias_.topRows(rows).rowwise() += top_.visible_bias.transpose();
  MultiplyIntoRows(gated_beta_.topRows(rows),
                   top_.hidden_factors_b.transpose(),
                   hidden_bias_.topRows(rows));
  hidden_bias_.topRows(rows).rowwise() += top_.hidden_bias.transpose();

  // Collapsed interactions cost one D x H product per style present (per
  // style of the row when rows run as GEMVs), factored ones F (D + H).
  int present = 0;
  for (char used : style_used_) present += used;
  if (rows <= kMaxRowsForGemv) {
    present = 0;
    for (int r = 0; r < rows; ++r) {
      int terms = 0;
      for (int s = 0; s < styles; ++s) terms += style_weight_(s, r) != 0;
      present = std::max(present, terms);
    }
  }
  collapsed_ =
      model_->interaction_cache != nullptr &&
      static_cast<double>(present) * v * h < static_cast<double>(f) * (v + h);

  // 3. Chains. Every path starts at its session's previous frame (plus noise
  // for Gaussian visibles, as gen_sharefeatfac.m).
  bool any_sampled = false;
  for (int j = 0; j < sessions; ++j) {
    Generator& g = *generators[order_[begin + j]];
    auto block = visible_.middleRows(row_begin_[j], row_count_[j]);
    block.rowwise() = g.blended_.row(0);
    if (!top_.binary_visible && g.init_noise_ > 0)
      g.rng_.AddNormalNoise(block, g.init_noise_);
    any_sampled |= !g.options_.mean_field;
  }
  const int iterations = generators[order_[begin]]->gibbs_iterations_;
  for (int k = 0; k < iterations; ++k) {
    HiddenProbabilities(rows, visible_);
    if (!any_sampled) {
      VisibleMean(rows, probs_);
      continue;
    }
    hidden_.topRows(rows) = probs_.topRows(rows);
    for (int j = 0; j < sessions; ++j) {
      Generator& g = *generators[order_[begin + j]];
      if (g.options_.mean_field) continue;
      auto block = hidden_.middleRows(row_begin_[j], row_count_[j]);
      g.rng_.SampleBernoulliInPlace(block);
    }
    VisibleMean(rows, hidden_);
  }
  // The final visible is the mean given the last probabilities ("otherwise
  // very noisy").
  VisibleMean(rows, probs_);

  // 4. Scatter back.
  for (int j = 0; j < sessions; ++j) {
    const int i = order_[begin + j];
    generators[i]->FinishStep(
        ConstMatrixRef(visible_.row(row_begin_[j]).data(), row_count_[j], v),
        frames[i]);
  }
}

void BatchStepper::HiddenProbabilities(int rows, const Matrix& visible) {
  auto probs = probs_.topRows(rows);
  if (collapsed_) {
    CollapsedProduct(rows, visible, /*transpose=*/false, &probs_);
  } else {
    auto factor = factor_.topRows(rows);
    MultiplyIntoRows(visible.topRows(rows), top_.visible_factors, factor);
    factor.array() *= gates_.topRows(rows).array();
    MultiplyIntoRows(factor, top_.hidden_factors.transpose(), probs);
  }
  probs += hidden_bias_.topRows(rows);
  SigmoidInPlace(probs);
}

void BatchStepper::VisibleMean(int rows, const Matrix& hidden) {
  auto visible = visible_.topRows(rows);
  if (collapsed_) {
    CollapsedProduct(rows, hidden, /*transpose=*/true, &visible_);
  } else {
    auto factor = factor_.topRows(rows);
    MultiplyIntoRows(hidden.topRows(rows), top_.hidden_factors, factor);
    factor.array() *= gates_.topRows(rows).array();
    MultiplyIntoRows(factor, top_.visible_factors.transpose(), visible);
  }
  visible += visible_bias_.topRows(rows);
  if (top_.binary_visible) SigmoidInPlace(visible);
}

void BatchStepper::CollapsedProduct(int rows,
                                    const Matrix& in,
                                    bool transpose,
                                    Matrix* out) {
  const auto& per_style = model_->interaction_cache->per_style;
  const int styles = model_->num_styles();
  const int cols = transpose ? top_.num_visible() : top_.num_hidden();
  if (rows <= kMaxRowsForGemv) {
    // One GEMV per term of each row, skipping the styles it does not use.
    for (int r = 0; r < rows; ++r) {
      auto row = out->row(r).head(cols);
      bool first = true;
      for (int s = 0; s < styles; ++s) {
        const float weight = style_weight_(s, r);
        if (weight == 0) continue;
        const Matrix& m = per_style[s];
        if (first) {
          if (transpose) {
            row.noalias() = in.row(r) * m.transpose();
          } else {
            row.noalias() = in.row(r) * m;
          }
          if (weight != 1.0f) row *= weight;
          first = false;
        } else if (transpose) {
          row.noalias() += weight * (in.row(r) * m.transpose());
        } else {
          row.noalias() += weight * (in.row(r) * m);
        }
      }
    }
    return;
  }
  // One GEMM per style present over all rows, weighted per row (weight 0 adds
  // an exact zero to rows without that style).
  auto result = out->topRows(rows).leftCols(cols);
  auto product = product_.topRows(rows).leftCols(cols);
  bool first = true;
  for (int s = 0; s < styles; ++s) {
    if (!style_used_[s]) continue;
    const Matrix& m = per_style[s];
    if (transpose) {
      product.noalias() = in.topRows(rows) * m.transpose();
    } else {
      product.noalias() = in.topRows(rows) * m;
    }
    const auto weights =
        style_weight_.row(s).head(rows).transpose().asDiagonal();
    if (first) {
      result.noalias() = weights * product;
      first = false;
    } else {
      result.noalias() += weights * product;
    }
  }
}

}  // namespace stylemotion
