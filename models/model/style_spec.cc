#include "models/model/style_spec.h"

#include <cmath>
#include <set>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace stylemotion {

absl::StatusOr<std::vector<float>> StyleVectorFromNamedWeights(
    const StyleModel& model,
    const std::vector<std::pair<std::string, float>>& named) {
  if (named.empty())
    return absl::InvalidArgumentError("style weights are empty");
  std::vector<float> weights(model.num_styles(), 0.0f);
  std::set<std::string> seen;
  for (const auto& [name, weight] : named) {
    const int index = model.FindStyle(name);
    if (index < 0) {
      return absl::NotFoundError(absl::StrCat(
          "unknown style '", name,
          "'; this model has: ", absl::StrJoin(model.style_names, ", ")));
    }
    if (!seen.insert(name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("style '", name, "' is named twice"));
    }
    if (!std::isfinite(weight)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "weight of style '", name, "' is not finite (", weight, ")"));
    }
    if (weight < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "weight of style '", name, "' is negative (", weight, ")"));
    }
    weights[index] = weight;
  }
  double sum = 0;
  for (float w : weights) sum += w;
  if (!(sum > 0))
    return absl::InvalidArgumentError("style weights are all zero");
  for (float& w : weights) w = static_cast<float>(w / sum);
  return weights;
}

absl::StatusOr<std::vector<float>> ParseStyleSpec(const StyleModel& model,
                                                  std::string_view spec) {
  std::vector<std::pair<std::string, float>> named;
  const absl::string_view text(spec.data(), spec.size());
  for (absl::string_view item :
       absl::StrSplit(text, ',', absl::SkipWhitespace())) {
    item = absl::StripAsciiWhitespace(item);
    std::vector<absl::string_view> parts =
        absl::StrSplit(item, absl::MaxSplits('=', 1));
    std::string name(absl::StripAsciiWhitespace(parts[0]));
    float weight = 1.0f;
    if (parts.size() == 2 &&
        !absl::SimpleAtof(absl::StripAsciiWhitespace(parts[1]), &weight)) {
      return absl::InvalidArgumentError(
          absl::StrCat("style '", name, "' has weight '", parts[1],
                       "', which is not a number"));
    }
    if (name.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("style spec item '", item, "' has no name"));
    }
    named.emplace_back(std::move(name), weight);
  }
  if (named.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("style spec '", text, "' names no style"));
  }
  return StyleVectorFromNamedWeights(model, named);
}

absl::Status ValidateStyleVector(const StyleModel& model,
                                 const std::vector<float>& weights) {
  if (static_cast<int>(weights.size()) != model.num_styles()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "style vector has ", weights.size(), " weights; the model has ",
        model.num_styles(), " styles"));
  }
  double sum = 0;
  for (int i = 0; i < model.num_styles(); ++i) {
    if (!std::isfinite(weights[i]) || weights[i] < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("weight of style '", model.style_names[i], "' is ",
                       weights[i], "; weights must be finite and >= 0"));
    }
    sum += weights[i];
  }
  if (!(sum > 0))
    return absl::InvalidArgumentError("style weights are all zero");
  return absl::OkStatus();
}

absl::StatusOr<StyleTarget> StyleTarget::Create(
    const StyleModel& model, const std::vector<float>& weights,
    double transition_seconds) {
  if (absl::Status s = ValidateStyleVector(model, weights); !s.ok()) return s;
  if (!std::isfinite(transition_seconds) || transition_seconds < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "transition of ", transition_seconds, " s; must be finite and >= 0"));
  }
  double sum = 0;
  for (float w : weights) sum += w;
  std::vector<float> normalised = weights;
  for (float& w : normalised) w = static_cast<float>(w / sum);
  return StyleTarget(std::move(normalised), transition_seconds);
}

std::string FormatStyleVector(const StyleModel& model,
                              const std::vector<float>& weights) {
  std::vector<std::string> items;
  for (size_t i = 0; i < weights.size() && i < model.style_names.size(); ++i) {
    if (weights[i] > 0)
      items.push_back(
          absl::StrFormat("%s=%.2f", model.style_names[i], weights[i]));
  }
  return absl::StrJoin(items, ",");
}

}  // namespace stylemotion
