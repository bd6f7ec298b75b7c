#ifndef STYLEMOTION_COMMON_CONFIG_ERROR_H_
#define STYLEMOTION_COMMON_CONFIG_ERROR_H_

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace stylemotion {

// The one wording of a rejected option, as Ceres words it, so every tool's
// errors read alike: "Invalid configuration. <field> = <value>. Violated
// constraint: <rule>".
inline absl::Status ConfigurationError(absl::string_view field,
                                       absl::string_view value,
                                       absl::string_view rule) {
  return absl::InvalidArgumentError(
      absl::StrCat("Invalid configuration. ", field, " = ", value,
                   ". Violated constraint: ", rule));
}

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_CONFIG_ERROR_H_
