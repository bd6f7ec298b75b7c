// Style vectors: parsing "march=0.5,quickwalk=0.5" and validating weights.
// Shared by the tools and the server so every front end rejects the same inputs
// the same way.
#ifndef STYLEMOTION_MODELS_MODEL_STYLE_SPEC_H_
#define STYLEMOTION_MODELS_MODEL_STYLE_SPEC_H_

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "models/model/model.h"

namespace stylemotion {

// Weights by style name -> a dense vector over model.style_names, normalised to
// sum 1. NOT_FOUND for an unknown style; INVALID_ARGUMENT for a style named
// twice or weights that are negative, non-finite or all zero. Messages name the
// style and value.
absl::StatusOr<std::vector<float>> StyleVectorFromNamedWeights(
    const StyleModel& model,
    const std::vector<std::pair<std::string, float>>& named);

// Parses "name=weight,name=weight" (spaces allowed) and applies the rules
// above.
absl::StatusOr<std::vector<float>> ParseStyleSpec(const StyleModel& model,
                                                  std::string_view spec);

// Checks a dense vector (size, sign, finiteness, non-zero sum).
absl::Status ValidateStyleVector(const StyleModel& model,
                                 const std::vector<float>& weights);

// A style change checked against a model: one finite weight >= 0 per style,
// not all zero, normalised to sum 1, and a finite transition >= 0 s. Only
// Create makes one, so the layers that take a StyleTarget (Generator::SetStyle,
// the server's sessions and bakes) cannot receive an unchecked value.
class StyleTarget {
 public:
  static absl::StatusOr<StyleTarget> Create(const StyleModel& model,
                                            const std::vector<float>& weights,
                                            double transition_seconds = 0);

  const std::vector<float>& weights() const { return weights_; }  // sum 1
  double transition_seconds() const { return transition_seconds_; }

 private:
  StyleTarget(std::vector<float> weights, double transition_seconds)
      : weights_(std::move(weights)), transition_seconds_(transition_seconds) {}

  std::vector<float> weights_;
  double transition_seconds_ = 0;
};

// "march=0.50,quickwalk=0.50", styles with weight > 0 only.
std::string FormatStyleVector(const StyleModel& model,
                              const std::vector<float>& weights);

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MODEL_STYLE_SPEC_H_
