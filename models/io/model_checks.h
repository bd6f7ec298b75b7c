// Internal to models/io: the checks a model file's load and ValidateModel
// share (sizes, tensor shapes, finite values, UTF-8, every section's rules),
// and the error wording ("error loading model <section>: ...").
#ifndef STYLEMOTION_MODELS_IO_MODEL_CHECKS_H_
#define STYLEMOTION_MODELS_IO_MODEL_CHECKS_H_

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "common/status_macros.h"
#include "models/model/model.h"

namespace stylemotion::model_file_internal {

using Shape = std::vector<int64_t>;

// Upper bound on the floats a file holds (tensors and seed clips): protobuf
// messages must stay under 2 GiB.
constexpr int64_t kMaxFileValues = kMaxModelValues;

constexpr char kLoading[] = "error loading";
constexpr char kValidating[] = "invalid";

// Prefixes an error with the section it failed in: "<verb> model <section>: ".
absl::Status InSection(absl::string_view verb, absl::string_view section,
                       const absl::Status& status);
// Prefixes an error with the file's path.
absl::Status WithPath(const std::string& path, const absl::Status& status);
std::string FormatShape(const Shape& shape);
Shape ShapeOf(const Matrix& m);
Shape ShapeOf(const Vector& v);
void ResizeTo(const Shape& shape, Matrix* m);
void ResizeTo(const Shape& shape, Vector* v);
// Protobuf refuses to parse string fields that are not UTF-8.
absl::Status CheckUtf8(absl::string_view field, const std::string& value);

template <typename T>
absl::Status CheckFinite(absl::string_view what, const T* values,
                         int64_t size) {
  for (int64_t i = 0; i < size; ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " has a non-finite value at index ", i, " (", values[i], ")"));
    }
  }
  return absl::OkStatus();
}

// Header sizes and the tensors they imply.
struct Sizes {
  ModelKind kind = ModelKind::kFcrbm;
  // FCRBM / top layer.
  int64_t visible = 0;
  int64_t hidden = 0;
  int64_t order = 0;
  int64_t factors = 0;
  int64_t features = 0;
  int64_t labels = 0;
  bool binary_visible = false;
  // HFCRBM bottom layer.
  int64_t bottom_visible = 0;
  int64_t bottom_hidden = 0;
  int64_t bottom_order = 0;
  bool bottom_reduced = true;

  // Visible units the features feed.
  int64_t model_visible() const {
    return kind == ModelKind::kHfcrbm ? bottom_visible : visible;
  }
};

// Sizes implied by the weights of a model in memory.
Sizes SizesOf(const StyleModel& model);
absl::Status CheckSizes(const Sizes& s);
absl::Status WrongShape(absl::string_view name, const Shape& expected,
                        const Shape& got);

// Calls fn(name, expected_shape, tensor) for every tensor of a model with sizes
// `s`, stopping at the first error. `M` is StyleModel or const StyleModel.
template <typename M, typename Fn>
absl::Status ForEachTensor(const Sizes& s, M& model, Fn&& fn) {
  auto& w = model.fcrbm;
  const int64_t past = s.order * s.visible;
  RETURN_IF_ERROR(
      fn("visible_factors", Shape{s.visible, s.factors}, w.visible_factors));
  RETURN_IF_ERROR(
      fn("hidden_factors", Shape{s.hidden, s.factors}, w.hidden_factors));
  RETURN_IF_ERROR(
      fn("feature_factors", Shape{s.features, s.factors}, w.feature_factors));
  RETURN_IF_ERROR(
      fn("past_factors_a", Shape{past, s.factors}, w.past_factors_a));
  RETURN_IF_ERROR(fn("visible_factors_a", Shape{s.visible, s.factors},
                     w.visible_factors_a));
  RETURN_IF_ERROR(
      fn("past_factors_b", Shape{past, s.factors}, w.past_factors_b));
  RETURN_IF_ERROR(
      fn("hidden_factors_b", Shape{s.hidden, s.factors}, w.hidden_factors_b));
  RETURN_IF_ERROR(
      fn("label_features", Shape{s.labels, s.features}, w.label_features));
  RETURN_IF_ERROR(fn("visible_bias", Shape{s.visible}, w.visible_bias));
  RETURN_IF_ERROR(fn("hidden_bias", Shape{s.hidden}, w.hidden_bias));
  if (s.kind != ModelKind::kHfcrbm) return absl::OkStatus();
  auto& b = model.bottom;
  const int64_t bottom_past = s.bottom_order * s.bottom_visible;
  RETURN_IF_ERROR(fn("bottom.visible_hidden",
                     Shape{s.bottom_hidden, s.bottom_visible},
                     b.visible_hidden));
  RETURN_IF_ERROR(fn("bottom.past_to_hidden",
                     Shape{s.bottom_hidden, bottom_past}, b.past_to_hidden));
  if (!s.bottom_reduced) {
    RETURN_IF_ERROR(fn("bottom.past_to_visible",
                       Shape{s.bottom_visible, bottom_past},
                       b.past_to_visible));
  }
  RETURN_IF_ERROR(
      fn("bottom.visible_bias", Shape{s.bottom_visible}, b.visible_bias));
  RETURN_IF_ERROR(
      fn("bottom.hidden_bias", Shape{s.bottom_hidden}, b.hidden_bias));
  return absl::OkStatus();
}

// Every rule of a model in memory; `verb` is kLoading or kValidating.
absl::Status ValidateModelImpl(const StyleModel& model, absl::string_view verb);

}  // namespace stylemotion::model_file_internal

#endif  // STYLEMOTION_MODELS_IO_MODEL_CHECKS_H_
