// The one spelling of the two interpolation modes, for every flag, request and
// report (the models' InterpolationMode and the API's enum): printed as
// "multipath" and "label"; read case-insensitively, with "multi_path",
// "multi-path", "style_label" and "style-label" also accepted.
#ifndef STYLEMOTION_COMMON_MODE_NAMES_H_
#define STYLEMOTION_COMMON_MODE_NAMES_H_

#include <optional>
#include <string>
#include <string_view>

#include "absl/strings/ascii.h"

namespace stylemotion {

inline constexpr char kMultiPathModeName[] = "multipath";
inline constexpr char kStyleLabelModeName[] = "label";

// true for a spelling of multi-path, false for one of style-label, nullopt
// for anything else.
inline std::optional<bool> ParseMultiPathModeName(std::string_view name) {
  const std::string lower =
      absl::AsciiStrToLower(absl::string_view(name.data(), name.size()));
  if (lower == "multipath" || lower == "multi_path" || lower == "multi-path")
    return true;
  if (lower == "label" || lower == "style_label" || lower == "style-label")
    return false;
  return std::nullopt;
}

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_MODE_NAMES_H_
