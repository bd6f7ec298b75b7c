// Contrastive-divergence training of the CRBM and the FCRBM over sets of
// sequences, following Taylor's code (docs/design/models.md sections 1.4, 2.2,
// 3.3). Mini-batch windows never cross a sequence boundary: a case is a frame
// whose `order` predecessors lie in the same sequence.
#ifndef STYLEMOTION_MODELS_TRAIN_TRAINING_H_
#define STYLEMOTION_MODELS_TRAIN_TRAINING_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/math/eigen_types.h"
#include "models/math/rng.h"
#include "models/math/weights.h"

namespace stylemotion {

// Training data: sequences of frames (T_i x D), each with one style label.
struct SequenceSet {
  std::vector<Matrix> sequences;
  std::vector<int> labels;  // one per sequence, in [0, num_labels)
  int num_labels = 0;
  // Replicate cases of rarer styles so every style contributes about equally
  // (make_balanced_clipped_137.m replicates whole sequences to the same end).
  bool balance_labels = true;
};

struct EpochReport {
  int epoch = 0;  // 1-based
  int total_epochs = 0;
  double reconstruction_error = 0;  // sum (v - v1)^2 per case, averaged
  double seconds = 0;               // wall time of this epoch
};

// Return false to stop training early (Ctrl-C); the weights so far are
// discarded.
using EpochCallback = std::function<bool(const EpochReport&)>;

struct CrbmTrainingOptions {
  int order = 12;
  int num_hidden = 360;
  bool reduced = true;  // no past-to-visible links
  int epochs = 500;
  int batch_size = 100;
  int cd_steps = 1;
  float learning_rate = 1e-3f;  // w, A, B and both biases (gaussiancrbm.m)
  float weight_decay = 2e-4f;   // on w, A, B; never on biases
  float momentum = 0.9f;
  int momentum_start_epoch = 6;  // momentum 0 for epochs 1-5
  float init_scale = 0.01f;
  float hidden_bias_init = -1.0f;  // "favor units being off"
  float past_noise = 0.0f;         // Taylor's CRBM adds none
  uint64_t seed = 1;
  int threads = 2;  // Eigen GEMM threads while training
};

struct FcrbmTrainingOptions {
  int order = 12;
  int num_hidden = 600;
  int num_factors = 200;
  int num_features = 100;
  bool binary_visible = false;
  int epochs = 200;
  int batch_size = 100;
  int cd_steps = 10;
  // gaussianfbm_sharefeatfac.m learning rates.
  float learning_rate_factors = 1e-2f;  // visfac, featfac, hidfac
  float learning_rate_past_a = 1e-3f;   // pastfacA, visfacA
  float learning_rate_past_b = 1e-2f;   // pastfacB, hidfacB
  float learning_rate_labels = 1e-3f;   // labelfeat
  float learning_rate_biases = 1e-2f;
  float weight_decay = 2e-4f;
  float momentum = 0.9f;
  int momentum_start_epoch = 6;
  float init_scale = 0.01f;
  // Initial scale of the label->feature and feature->factor weights. Every
  // interaction is gated by zeta = (y R) C, so with Taylor's 0.01 for both the
  // gates start near 1e-3, the three-way gradients are of order zeta and weight
  // decay wins on small data sets.
  float gate_init_scale = 0.3f;
  float past_noise = 1.0f;  // N(0, past_noise^2) added to the past (Taylor: 1)
  // History mixing (not in Taylor's code): each case's past becomes
  // (1 - m) own + m another case's of the mini-batch (mostly another style),
  // m ~ U(0, past_mix), before the noise. Multi-path generation feeds every
  // path such a blended history; this trains the label to decide what follows
  // it. 0: off.
  float past_mix = 0.0f;
  uint64_t seed = 1;
  int threads = 2;
};

// FcrbmTrainingOptions::past_mix on one mini-batch: row i of `past` becomes
// (1 - m) row i + m row j, with j another row and m ~ U(0, max_mix), both
// taken from the rows before mixing (`unmixed` is scratch).
void MixPasts(float max_mix, Rng* rng, Matrix* past, Matrix* unmixed);

absl::Status Validate(const CrbmTrainingOptions& options);
absl::Status Validate(const FcrbmTrainingOptions& options);
absl::Status Validate(const SequenceSet& data, int order);

absl::StatusOr<CrbmWeights> TrainCrbm(const SequenceSet& data,
                                      const CrbmTrainingOptions& options,
                                      const EpochCallback& on_epoch = nullptr);
absl::StatusOr<FcrbmWeights> TrainFcrbm(
    const SequenceSet& data, const FcrbmTrainingOptions& options,
    const EpochCallback& on_epoch = nullptr);

// Mean reconstruction error sum (v - v1)^2 per case of one CD step without
// updates, for monitoring and tests.
double CrbmReconstructionError(const CrbmWeights& w, const SequenceSet& data,
                               uint64_t seed);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_TRAIN_TRAINING_H_
