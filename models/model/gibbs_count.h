// A number of Gibbs iterations per generated frame, checked once where it
// enters (a flag, a model file, a request, GeneratorOptions) and carried as a
// type, so the layers that take a GibbsCount cannot receive an unchecked value.
#ifndef STYLEMOTION_MODELS_MODEL_GIBBS_COUNT_H_
#define STYLEMOTION_MODELS_MODEL_GIBBS_COUNT_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace stylemotion {

// The most Gibbs iterations per frame anything may run: a model's default, a
// generator's option, a request.
inline constexpr int kMaxGibbsIterations = 10000;

class GibbsCount {
 public:
  // `count` in [1, kMaxGibbsIterations]; else INVALID_ARGUMENT naming `field`.
  static absl::StatusOr<GibbsCount> Create(int count, absl::string_view field);

  // A request's count, where 0 means `model_default` (itself a GibbsCount):
  // `requested` in [0, kMaxGibbsIterations]; else INVALID_ARGUMENT naming
  // `field`.
  static absl::StatusOr<GibbsCount> Resolve(int requested,
                                            GibbsCount model_default,
                                            absl::string_view field);

  // 100, numGibbs in Taylor's gen_sharefeatfac.m: a new model's default.
  static GibbsCount ReferenceDefault() { return GibbsCount(100); }

  int value() const { return value_; }

 private:
  explicit GibbsCount(int value) : value_(value) {}
  int value_;
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_MODEL_GIBBS_COUNT_H_
