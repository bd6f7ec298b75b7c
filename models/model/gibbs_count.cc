#include "models/model/gibbs_count.h"

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace stylemotion {

absl::StatusOr<GibbsCount> GibbsCount::Create(int count,
                                              absl::string_view field) {
  if (count < 1 || count > kMaxGibbsIterations) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " = ", count, "; must be in [1, ", kMaxGibbsIterations, "]"));
  }
  return GibbsCount(count);
}

absl::StatusOr<GibbsCount> GibbsCount::Resolve(int requested,
                                               GibbsCount model_default,
                                               absl::string_view field) {
  if (requested == 0) return model_default;
  if (requested < 0 || requested > kMaxGibbsIterations) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = ", requested, "; must be in [0, ",
                     kMaxGibbsIterations, "] (0: the model's default)"));
  }
  return GibbsCount(requested);
}

}  // namespace stylemotion
