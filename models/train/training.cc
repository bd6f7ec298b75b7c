#include "models/train/training.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "common/config_error.h"
#include "common/status_macros.h"
#include "models/math/activation.h"
#include "models/math/crbm_math.h"
#include "models/math/fcrbm_math.h"
#include "models/math/rng.h"

namespace stylemotion {
namespace {

// One training case: frame `frame` of sequence `sequence`.
struct Case {
  int sequence;
  int frame;
};

// Checks the fields of one options struct and keeps the first violation,
// naming the field "<options>::<field>".
class OptionRules {
 public:
  explicit OptionRules(absl::string_view options) : options_(options) {}

  template <typename T>
  void Require(bool ok, absl::string_view field, T value,
               absl::string_view rule) {
    if (ok || !status_.ok()) return;
    status_ = ConfigurationError(absl::StrCat(options_, "::", field),
                                 absl::StrCat(value), rule);
  }
  absl::Status status() const { return status_; }

 private:
  std::string options_;
  absl::Status status_;
};

// The rules both trainers' options share.
template <typename Options>
void RequireCommonOptions(const Options& o, OptionRules* rules) {
  rules->Require(o.order >= 1 && o.order <= 1000, "order", o.order,
                 "in [1, 1000]");
  rules->Require(o.num_hidden >= 1 && o.num_hidden <= 100000, "num_hidden",
                 o.num_hidden, "in [1, 100000]");
  rules->Require(o.epochs >= 1 && o.epochs <= 1000000, "epochs", o.epochs,
                 "in [1, 1000000]");
  rules->Require(o.batch_size >= 1 && o.batch_size <= 100000, "batch_size",
                 o.batch_size, "in [1, 100000]");
  rules->Require(o.cd_steps >= 1 && o.cd_steps <= 1000, "cd_steps", o.cd_steps,
                 "in [1, 1000]");
  rules->Require(std::isfinite(o.weight_decay) && o.weight_decay >= 0,
                 "weight_decay", o.weight_decay, "finite and >= 0");
  rules->Require(o.momentum >= 0 && o.momentum < 1, "momentum", o.momentum,
                 "in [0, 1)");
  rules->Require(std::isfinite(o.past_noise) && o.past_noise >= 0, "past_noise",
                 o.past_noise, "finite and >= 0");
  rules->Require(o.threads >= 1 && o.threads <= 256, "threads", o.threads,
                 "in [1, 256]");
}

// Every valid frame of every sequence, stylistically balanced if asked,
// permuted once before training as preprocess2.m does.
std::vector<Case> BuildCases(const SequenceSet& data, int order, Rng* rng) {
  std::vector<std::vector<Case>> by_label(std::max(1, data.num_labels));
  for (int s = 0; s < static_cast<int>(data.sequences.size()); ++s) {
    const int label = data.num_labels > 0 ? data.labels[s] : 0;
    for (int t = order; t < data.sequences[s].rows(); ++t)
      by_label[label].push_back({s, t});
  }
  size_t largest = 0;
  for (const auto& cases : by_label) largest = std::max(largest, cases.size());
  std::vector<Case> cases;
  for (const auto& label_cases : by_label) {
    if (label_cases.empty()) continue;
    const size_t copies =
        data.balance_labels
            ? std::max<size_t>(
                  1, (largest + label_cases.size() / 2) / label_cases.size())
            : 1;
    for (size_t c = 0; c < copies; ++c) {
      cases.insert(cases.end(), label_cases.begin(), label_cases.end());
    }
  }
  // Fisher-Yates with our own RNG so the permutation is the same everywhere.
  for (size_t i = cases.size(); i > 1; --i) {
    const size_t j = rng->NextUint32() % i;
    std::swap(cases[i - 1], cases[j]);
  }
  return cases;
}

struct Batch {
  Matrix visible;  // N x D
  Matrix past;     // N x nD
  Matrix labels;   // N x L (one-hot)
};

void GatherBatch(const SequenceSet& data, const std::vector<Case>& cases,
                 size_t begin, size_t end, int order, Batch* batch) {
  const int n = static_cast<int>(end - begin);
  const int dims = static_cast<int>(data.sequences[0].cols());
  batch->visible.resize(n, dims);
  batch->past.resize(n, order * dims);
  batch->labels.setZero(n, std::max(1, data.num_labels));
  for (int i = 0; i < n; ++i) {
    const Case& c = cases[begin + i];
    const Matrix& sequence = data.sequences[c.sequence];
    batch->visible.row(i) = sequence.row(c.frame);
    GatherPast(sequence, order, c.frame, batch->past.row(i).data());
    if (data.num_labels > 0) batch->labels(i, data.labels[c.sequence]) = 1.0f;
  }
}

// delta <- momentum * delta + rate * (gradient / N - decay * theta); theta +=
// delta.
void ApplyUpdate(float momentum, float rate, float decay, float inverse_batch,
                 const Matrix& gradient, Matrix* delta, Matrix* theta) {
  *delta =
      momentum * *delta + rate * (inverse_batch * gradient - decay * *theta);
  *theta += *delta;
}
void ApplyUpdate(float momentum, float rate, float inverse_batch,
                 const Vector& gradient, Vector* delta, Vector* theta) {
  *delta = momentum * *delta + (rate * inverse_batch) * gradient;
  *theta += *delta;
}

Matrix RandomMatrix(int rows, int cols, float scale, Rng* rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i)
    m.data()[i] = scale * rng->Normal();
  return m;
}

// Runs Eigen's GEMMs on `threads` cores for the duration of training only:
// serving code stays single-threaded per product.
class ScopedEigenThreads {
 public:
  explicit ScopedEigenThreads(int threads) : previous_(Eigen::nbThreads()) {
    Eigen::setNbThreads(threads);
  }
  ~ScopedEigenThreads() { Eigen::setNbThreads(previous_); }

 private:
  int previous_;
};

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

void MixPasts(float max_mix, Rng* rng, Matrix* past, Matrix* unmixed) {
  const Eigen::Index n = past->rows();
  if (n < 2) return;
  *unmixed = *past;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index j =
        (i + 1 + static_cast<Eigen::Index>(rng->NextUint32() % (n - 1))) % n;
    const float m = max_mix * rng->Uniform();
    past->row(i) = (1 - m) * unmixed->row(i) + m * unmixed->row(j);
  }
}

// Upper bounds keep a typo (--hidden=2000000000) from reaching the allocator.
absl::Status Validate(const CrbmTrainingOptions& o) {
  OptionRules rules("CrbmTrainingOptions");
  RequireCommonOptions(o, &rules);
  rules.Require(std::isfinite(o.learning_rate) && o.learning_rate > 0,
                "learning_rate", o.learning_rate, "finite and > 0");
  return rules.status();
}

absl::Status Validate(const FcrbmTrainingOptions& o) {
  OptionRules rules("FcrbmTrainingOptions");
  RequireCommonOptions(o, &rules);
  rules.Require(o.num_factors >= 1 && o.num_factors <= 100000, "num_factors",
                o.num_factors, "in [1, 100000]");
  rules.Require(o.num_features >= 1 && o.num_features <= 100000, "num_features",
                o.num_features, "in [1, 100000]");
  rules.Require(o.gate_init_scale > 0 && o.gate_init_scale <= 10,
                "gate_init_scale", o.gate_init_scale, "in (0, 10]");
  for (const auto& [name, rate] :
       {std::pair<const char*, float>{"learning_rate_factors",
                                      o.learning_rate_factors},
        {"learning_rate_past_a", o.learning_rate_past_a},
        {"learning_rate_past_b", o.learning_rate_past_b},
        {"learning_rate_labels", o.learning_rate_labels},
        {"learning_rate_biases", o.learning_rate_biases}}) {
    rules.Require(std::isfinite(rate) && rate >= 0, name, rate,
                  "finite and >= 0");
  }
  rules.Require(o.past_mix >= 0 && o.past_mix <= 1, "past_mix", o.past_mix,
                "in [0, 1]");
  return rules.status();
}

namespace {

absl::Status CheckModelSize(absl::string_view layer, int64_t weights) {
  if (weights > kMaxModelValues) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Invalid training options: the ", layer, " would have ", weights,
        " weights; a model holds at most ", kMaxModelValues));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status Validate(const SequenceSet& data, int order) {
  if (data.sequences.empty())
    return absl::InvalidArgumentError("training data has no sequences");
  if (data.labels.size() != data.sequences.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("training data has ", data.sequences.size(),
                     " sequences but ", data.labels.size(), " labels"));
  }
  const Eigen::Index dims = data.sequences[0].cols();
  bool any_case = false;
  for (size_t s = 0; s < data.sequences.size(); ++s) {
    const Matrix& sequence = data.sequences[s];
    if (sequence.cols() != dims || dims == 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "sequence ", s, " has ", sequence.cols(), " dims, expected ", dims));
    }
    if (!sequence.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("sequence ", s, " has non-finite values"));
    }
    if (data.labels[s] < 0 || data.labels[s] >= std::max(1, data.num_labels)) {
      return absl::InvalidArgumentError(
          absl::StrCat("sequence ", s, " has label ", data.labels[s],
                       " outside [0, ", data.num_labels, ")"));
    }
    any_case |= sequence.rows() > order;
  }
  if (!any_case) {
    return absl::InvalidArgumentError(
        absl::StrCat("no sequence is longer than the model order ", order));
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------
// CRBM (gaussiancrbm.m), optionally reduced.

namespace {

struct CrbmGradients {
  Matrix visible_hidden, past_to_hidden, past_to_visible;
  Vector visible_bias, hidden_bias;
};

// One CD-k pass over a batch; fills gradients (pos - neg, summed over cases)
// and returns sum (v - v1)^2.
double CrbmContrastiveDivergence(const CrbmWeights& w, const Batch& batch,
                                 int cd_steps, Rng* rng, CrbmGradients* g) {
  Matrix hidden_bias, visible_bias;
  CrbmHiddenBiasFromPast(w, batch.past, &hidden_bias);
  CrbmVisibleBiasFromPast(w, batch.past, &visible_bias);
  Matrix positive_probs;
  CrbmHiddenProbabilities(w, batch.visible, hidden_bias, &positive_probs);
  Matrix positive_hidden = positive_probs;
  rng->SampleBernoulliInPlace(positive_hidden);

  Matrix hidden = positive_hidden;
  Matrix negative_visible, negative_probs;
  double reconstruction_error = 0;
  for (int k = 1; k <= cd_steps; ++k) {
    CrbmVisibleMean(w, hidden, visible_bias, &negative_visible);
    CrbmHiddenProbabilities(w, negative_visible, hidden_bias, &negative_probs);
    if (k == 1)
      reconstruction_error = (batch.visible - negative_visible).squaredNorm();
    if (k < cd_steps) {
      hidden = negative_probs;
      rng->SampleBernoulliInPlace(hidden);
    }
  }
  // Positive statistics use the binary h0, negative ones the probabilities
  // (Taylor).
  g->visible_hidden.noalias() = positive_hidden.transpose() * batch.visible;
  g->visible_hidden.noalias() -= negative_probs.transpose() * negative_visible;
  const Matrix hidden_difference = positive_hidden - negative_probs;
  const Matrix visible_difference = batch.visible - negative_visible;
  g->past_to_hidden.noalias() = hidden_difference.transpose() * batch.past;
  if (!w.reduced())
    g->past_to_visible.noalias() = visible_difference.transpose() * batch.past;
  g->visible_bias = visible_difference.colwise().sum().transpose();
  g->hidden_bias = hidden_difference.colwise().sum().transpose();
  return reconstruction_error;
}

// What the shared epoch loop needs of either trainer's options.
struct EpochSettings {
  int epochs = 0;
  int batch_size = 0;
  int momentum_start_epoch = 0;
  float momentum = 0;
};

template <typename Options>
EpochSettings EpochSettingsOf(const Options& o) {
  return {o.epochs, o.batch_size, o.momentum_start_epoch, o.momentum};
}

// The epoch loop both trainers share: per epoch, the cases in mini-batches
// (gathered into *batch), `step(momentum, 1 / batch size)` running one batch's
// contrastive divergence and updates and returning its reconstruction error;
// then `diverged(epoch)` and the epoch report.
template <typename StepFn, typename DivergedFn>
absl::Status RunEpochs(const SequenceSet& data, const std::vector<Case>& cases,
                       int order, const EpochSettings& settings,
                       const EpochCallback& on_epoch, Batch* batch,
                       StepFn&& step, DivergedFn&& diverged) {
  for (int epoch = 1; epoch <= settings.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    const float momentum =
        epoch >= settings.momentum_start_epoch ? settings.momentum : 0.0f;
    double error = 0;
    for (size_t begin = 0; begin < cases.size(); begin += settings.batch_size) {
      const size_t end = std::min(cases.size(), begin + settings.batch_size);
      GatherBatch(data, cases, begin, end, order, batch);
      error += step(momentum, 1.0f / static_cast<float>(end - begin));
    }
    RETURN_IF_ERROR(diverged(epoch));
    const EpochReport report{epoch, settings.epochs, error / cases.size(),
                             SecondsSince(start)};
    if (on_epoch && !on_epoch(report))
      return absl::CancelledError("training cancelled");
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CrbmWeights> TrainCrbm(const SequenceSet& data,
                                      const CrbmTrainingOptions& options,
                                      const EpochCallback& on_epoch) {
  if (absl::Status s = Validate(options); !s.ok()) return s;
  if (absl::Status s = Validate(data, options.order); !s.ok()) return s;
  const int64_t dims64 = data.sequences[0].cols();
  const int64_t crbm_weights =
      dims64 * options.num_hidden * (1 + options.order) +
      (options.reduced ? 0 : dims64 * dims64 * options.order);
  if (absl::Status s = CheckModelSize("CRBM", crbm_weights); !s.ok()) return s;
  ScopedEigenThreads threads(options.threads);
  Rng rng(options.seed);
  const int dims = static_cast<int>(data.sequences[0].cols());
  const int n = options.order;
  const int hidden = options.num_hidden;

  CrbmWeights w;
  w.order = n;
  w.visible_hidden = RandomMatrix(hidden, dims, options.init_scale, &rng);
  w.past_to_hidden = RandomMatrix(hidden, n * dims, options.init_scale, &rng);
  if (!options.reduced) {
    w.past_to_visible = RandomMatrix(dims, n * dims, options.init_scale, &rng);
  }
  w.visible_bias = Vector::NullaryExpr(
      dims, [&] { return options.init_scale * rng.Normal(); });
  w.hidden_bias = Vector::NullaryExpr(hidden, [&] {
    return options.hidden_bias_init + options.init_scale * rng.Normal();
  });

  CrbmWeights delta;
  delta.visible_hidden.setZero(hidden, dims);
  delta.past_to_hidden.setZero(hidden, n * dims);
  delta.past_to_visible.setZero(w.past_to_visible.rows(),
                                w.past_to_visible.cols());
  delta.visible_bias.setZero(dims);
  delta.hidden_bias.setZero(hidden);

  const std::vector<Case> cases = BuildCases(data, n, &rng);
  Batch batch;
  CrbmGradients g;
  auto step = [&](float momentum, float inverse) {
    if (options.past_noise > 0)
      rng.AddNormalNoise(batch.past, options.past_noise);
    const double error =
        CrbmContrastiveDivergence(w, batch, options.cd_steps, &rng, &g);
    const float rate = options.learning_rate;
    ApplyUpdate(momentum, rate, options.weight_decay, inverse, g.visible_hidden,
                &delta.visible_hidden, &w.visible_hidden);
    ApplyUpdate(momentum, rate, options.weight_decay, inverse, g.past_to_hidden,
                &delta.past_to_hidden, &w.past_to_hidden);
    if (!w.reduced()) {
      ApplyUpdate(momentum, rate, options.weight_decay, inverse,
                  g.past_to_visible, &delta.past_to_visible,
                  &w.past_to_visible);
    }
    ApplyUpdate(momentum, rate, inverse, g.visible_bias, &delta.visible_bias,
                &w.visible_bias);
    ApplyUpdate(momentum, rate, inverse, g.hidden_bias, &delta.hidden_bias,
                &w.hidden_bias);
    return error;
  };
  auto diverged = [&](int epoch) -> absl::Status {
    if (w.visible_hidden.allFinite() && w.past_to_hidden.allFinite())
      return absl::OkStatus();
    return absl::InternalError(absl::StrCat("CRBM training diverged at epoch ",
                                            epoch, "; lower learning_rate"));
  };
  RETURN_IF_ERROR(RunEpochs(data, cases, n, EpochSettingsOf(options), on_epoch,
                            &batch, step, diverged));
  return w;
}

double CrbmReconstructionError(const CrbmWeights& w, const SequenceSet& data,
                               uint64_t seed) {
  Rng rng(seed);
  SequenceSet unbalanced = data;
  unbalanced.balance_labels = false;
  const std::vector<Case> cases = BuildCases(unbalanced, w.order, &rng);
  Batch batch;
  CrbmGradients g;
  double error = 0;
  for (size_t begin = 0; begin < cases.size(); begin += 500) {
    const size_t end = std::min(cases.size(), begin + 500);
    GatherBatch(unbalanced, cases, begin, end, w.order, &batch);
    error += CrbmContrastiveDivergence(w, batch, 1, &rng, &g);
  }
  return error / cases.size();
}

// ---------------------------------------------------------------------------------
// FCRBM (gaussianfbm_sharefeatfac.m), Gaussian or binary visibles.

namespace {

FcrbmWeights FcrbmZeros(int dims, int hidden, int factors, int features,
                        int labels, int n) {
  FcrbmWeights z;
  z.order = n;
  z.visible_factors.setZero(dims, factors);
  z.hidden_factors.setZero(hidden, factors);
  z.feature_factors.setZero(features, factors);
  z.past_factors_a.setZero(n * dims, factors);
  z.visible_factors_a.setZero(dims, factors);
  z.past_factors_b.setZero(n * dims, factors);
  z.hidden_factors_b.setZero(hidden, factors);
  z.label_features.setZero(labels, features);
  z.visible_bias.setZero(dims);
  z.hidden_bias.setZero(hidden);
  return z;
}

// Scratch and gradients of one FCRBM CD-k pass, kept across batches to avoid
// reallocating.
struct FcrbmPass {
  Matrix gates, features, alpha, beta, visible_bias, hidden_bias;
  Matrix scratch, positive_probs, hidden, negative_visible, negative_probs;
  FcrbmWeights gradient;  // pos - neg, summed over cases
};

double FcrbmContrastiveDivergence(const FcrbmWeights& w, const Batch& batch,
                                  int cd_steps, Rng* rng, FcrbmPass* p) {
  p->features.noalias() = batch.labels * w.label_features;
  p->gates.noalias() = p->features * w.feature_factors;
  FcrbmPastProjections(w, batch.past, &p->alpha, &p->beta);
  FcrbmDynamicBiases(w, p->alpha, p->beta, p->gates, &p->visible_bias,
                     &p->hidden_bias);
  FcrbmHiddenProbabilities(w, batch.visible, p->gates, p->hidden_bias,
                           &p->scratch, &p->positive_probs);
  p->hidden = p->positive_probs;
  rng->SampleBernoulliInPlace(p->hidden);
  double reconstruction_error = 0;
  for (int k = 1; k <= cd_steps; ++k) {
    FcrbmVisibleMean(w, p->hidden, p->gates, p->visible_bias, &p->scratch,
                     &p->negative_visible);
    FcrbmHiddenProbabilities(w, p->negative_visible, p->gates, p->hidden_bias,
                             &p->scratch, &p->negative_probs);
    if (k == 1)
      reconstruction_error =
          (batch.visible - p->negative_visible).squaredNorm();
    if (k < cd_steps) {
      p->hidden = p->negative_probs;
      rng->SampleBernoulliInPlace(p->hidden);
    }
  }

  // Statistics use probabilities in both phases ("smoothed"),
  // docs/design/models.md 3.3.
  const Matrix& v0 = batch.visible;
  const Matrix& q0 = p->positive_probs;
  const Matrix& v1 = p->negative_visible;
  const Matrix& q1 = p->negative_probs;
  const Matrix& zeta = p->gates;
  const Matrix vwv0 = v0 * w.visible_factors, vwv1 = v1 * w.visible_factors;
  const Matrix qwh0 = q0 * w.hidden_factors, qwh1 = q1 * w.hidden_factors;
  const Matrix dv = v0 - v1, dq = q0 - q1;
  const Matrix dv_wa = dv * w.visible_factors_a;
  const Matrix dq_wb = dq * w.hidden_factors_b;
  FcrbmWeights& g = p->gradient;
  g.visible_factors.noalias() = v0.transpose() * zeta.cwiseProduct(qwh0);
  g.visible_factors.noalias() -= v1.transpose() * zeta.cwiseProduct(qwh1);
  g.hidden_factors.noalias() = q0.transpose() * zeta.cwiseProduct(vwv0);
  g.hidden_factors.noalias() -= q1.transpose() * zeta.cwiseProduct(vwv1);
  g.visible_factors_a.noalias() = dv.transpose() * zeta.cwiseProduct(p->alpha);
  g.past_factors_a.noalias() =
      batch.past.transpose() * zeta.cwiseProduct(dv_wa);
  g.past_factors_b.noalias() =
      batch.past.transpose() * zeta.cwiseProduct(dq_wb);
  g.hidden_factors_b.noalias() = dq.transpose() * zeta.cwiseProduct(p->beta);
  const Matrix gate_gradient =
      vwv0.cwiseProduct(qwh0) - vwv1.cwiseProduct(qwh1) +
      dv_wa.cwiseProduct(p->alpha) + p->beta.cwiseProduct(dq_wb);
  g.feature_factors.noalias() = p->features.transpose() * gate_gradient;
  g.label_features.noalias() = batch.labels.transpose() *
                               (gate_gradient * w.feature_factors.transpose());
  g.visible_bias = dv.colwise().sum().transpose();
  g.hidden_bias = dq.colwise().sum().transpose();
  return reconstruction_error;
}

}  // namespace

absl::StatusOr<FcrbmWeights> TrainFcrbm(const SequenceSet& data,
                                        const FcrbmTrainingOptions& options,
                                        const EpochCallback& on_epoch) {
  if (absl::Status s = Validate(options); !s.ok()) return s;
  if (absl::Status s = Validate(data, options.order); !s.ok()) return s;
  if (data.num_labels < 1)
    return absl::InvalidArgumentError("FCRBM training needs labels");
  {
    // visfac, hidfac, the two past factor sets, featfac, labelfeat.
    const int64_t v = data.sequences[0].cols(), f = options.num_factors;
    const int64_t fcrbm_weights =
        f * (v + options.num_hidden + options.order * v * 2 +
             options.num_features * 3) +
        int64_t{data.num_labels} * options.num_features;
    if (absl::Status s = CheckModelSize("FCRBM", fcrbm_weights); !s.ok())
      return s;
  }
  ScopedEigenThreads threads(options.threads);
  Rng rng(options.seed);
  const int dims = static_cast<int>(data.sequences[0].cols());
  const int n = options.order, hidden = options.num_hidden,
            factors = options.num_factors;
  const int features = options.num_features, labels = data.num_labels;
  const float s = options.init_scale;

  FcrbmWeights w;
  w.order = n;
  w.binary_visible = options.binary_visible;
  w.visible_factors = RandomMatrix(dims, factors, s, &rng);
  w.hidden_factors = RandomMatrix(hidden, factors, s, &rng);
  w.feature_factors =
      RandomMatrix(features, factors, options.gate_init_scale, &rng);
  w.past_factors_a = RandomMatrix(n * dims, factors, s, &rng);
  w.visible_factors_a = RandomMatrix(dims, factors, s, &rng);
  w.past_factors_b = RandomMatrix(n * dims, factors, s, &rng);
  w.hidden_factors_b = RandomMatrix(hidden, factors, s, &rng);
  w.label_features =
      RandomMatrix(labels, features, options.gate_init_scale, &rng);
  w.visible_bias.setZero(dims);
  w.hidden_bias.setZero(hidden);
  FcrbmWeights delta = FcrbmZeros(dims, hidden, factors, features, labels, n);

  const std::vector<Case> cases = BuildCases(data, n, &rng);
  Batch batch;
  Matrix unmixed_past;
  FcrbmPass pass;
  const float decay = options.weight_decay;
  auto step = [&](float mu, float inverse) {
    if (options.past_mix > 0)
      MixPasts(options.past_mix, &rng, &batch.past, &unmixed_past);
    if (options.past_noise > 0)
      rng.AddNormalNoise(batch.past, options.past_noise);
    const double error =
        FcrbmContrastiveDivergence(w, batch, options.cd_steps, &rng, &pass);
    const FcrbmWeights& g = pass.gradient;
    ApplyUpdate(mu, options.learning_rate_factors, decay, inverse,
                g.visible_factors, &delta.visible_factors, &w.visible_factors);
    ApplyUpdate(mu, options.learning_rate_factors, decay, inverse,
                g.hidden_factors, &delta.hidden_factors, &w.hidden_factors);
    ApplyUpdate(mu, options.learning_rate_factors, decay, inverse,
                g.feature_factors, &delta.feature_factors, &w.feature_factors);
    ApplyUpdate(mu, options.learning_rate_past_a, decay, inverse,
                g.past_factors_a, &delta.past_factors_a, &w.past_factors_a);
    ApplyUpdate(mu, options.learning_rate_past_a, decay, inverse,
                g.visible_factors_a, &delta.visible_factors_a,
                &w.visible_factors_a);
    ApplyUpdate(mu, options.learning_rate_past_b, decay, inverse,
                g.past_factors_b, &delta.past_factors_b, &w.past_factors_b);
    ApplyUpdate(mu, options.learning_rate_past_b, decay, inverse,
                g.hidden_factors_b, &delta.hidden_factors_b,
                &w.hidden_factors_b);
    ApplyUpdate(mu, options.learning_rate_labels, decay, inverse,
                g.label_features, &delta.label_features, &w.label_features);
    ApplyUpdate(mu, options.learning_rate_biases, inverse, g.visible_bias,
                &delta.visible_bias, &w.visible_bias);
    ApplyUpdate(mu, options.learning_rate_biases, inverse, g.hidden_bias,
                &delta.hidden_bias, &w.hidden_bias);
    return error;
  };
  auto diverged = [&](int epoch) -> absl::Status {
    if (w.visible_factors.allFinite() && w.hidden_factors.allFinite() &&
        w.past_factors_b.allFinite())
      return absl::OkStatus();
    return absl::InternalError(absl::StrCat("FCRBM training diverged at epoch ",
                                            epoch,
                                            "; lower the learning rates"));
  };
  RETURN_IF_ERROR(RunEpochs(data, cases, n, EpochSettingsOf(options), on_epoch,
                            &batch, step, diverged));
  return w;
}

}  // namespace stylemotion
