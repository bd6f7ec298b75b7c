// Checks of `stylemotion` command lines made before anything is sent, so a
// typo fails at once with exit code 2 (the server checks again).
#ifndef STYLEMOTION_CLIENT_CLI_CHECKS_H_
#define STYLEMOTION_CLIENT_CLI_CHECKS_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/time/time.h"
#include "client/style_schedule.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

namespace v1 = ::stylemotion::v1;

// The schedule's styles and the mode against the model.
std::optional<std::string> CheckAgainstModel(const v1::ModelInfo& model,
                                             const StyleSchedule& schedule,
                                             v1::InterpolationMode mode);

// A key at or after the end of the motion would never apply: say so rather
// than drop it.
std::optional<std::string> KeyBeyondTheEnd(const StyleSchedule& schedule,
                                           absl::Duration duration);

// The flags' syntax and values, by absl's rules, before absl parses them.
std::optional<std::string> FlagSyntaxError(const std::vector<char*>& args);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_CLI_CHECKS_H_
