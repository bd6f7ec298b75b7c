#include "client/cli_checks.h"

#include <algorithm>

#include "absl/flags/commandlineflag.h"
#include "absl/flags/reflection.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/types.h"

namespace stylemotion::client {

// Checks the schedule's styles and the mode against the model, so a typo fails
// before a session starts (the server checks again).
std::optional<std::string> CheckAgainstModel(const v1::ModelInfo& model,
                                             const StyleSchedule& schedule,
                                             v1::InterpolationMode mode) {
  for (const StyleKeyframe& key : schedule) {
    for (const auto& [name, weight] : key.weights) {
      if (std::find(model.styles().begin(), model.styles().end(), name) ==
          model.styles().end()) {
        return absl::StrCat("model ", model.id(), " has no style '", name,
                            "'; its styles are ",
                            absl::StrJoin(model.styles(), ", "));
      }
    }
  }
  if (mode != v1::INTERPOLATION_MODE_UNSPECIFIED && model.modes_size() > 0 &&
      std::find(model.modes().begin(), model.modes().end(), mode) ==
          model.modes().end()) {
    std::vector<std::string> names;
    for (int m : model.modes()) {
      names.push_back(
          InterpolationModeToString(static_cast<v1::InterpolationMode>(m)));
    }
    return absl::StrCat("model ", model.id(), " does not support --mode=",
                        InterpolationModeToString(mode), "; it supports ",
                        absl::StrJoin(names, ", "));
  }
  return std::nullopt;
}

// A key at or after the end of the motion would never apply: say so rather
// than drop it.
std::optional<std::string> KeyBeyondTheEnd(const StyleSchedule& schedule,
                                           absl::Duration duration) {
  for (const StyleKeyframe& key : schedule) {
    if (key.at >= duration) {
      return absl::StrCat("--at ", absl::FormatDuration(key.at),
                          " is not before the end of the motion (--duration=",
                          absl::FormatDuration(duration), ")");
    }
  }
  return std::nullopt;
}

// abseil's flag parser exits with 1 on an unknown flag or a bad value; this
// CLI promises 2 for bad arguments, so it checks them first, by absl's rules
// (--name=value, --name value for non-bool flags, --noname for bools, "--"
// ends the flags). Command lines that read flags from elsewhere (--flagfile,
// --fromenv, --tryfromenv) or excuse unknown ones (--undefok) are left to
// absl whole. A value is checked by parsing it into its flag, which absl then
// sets again in order.
std::optional<std::string> FlagSyntaxError(const std::vector<char*>& args) {
  auto flag_name = [](absl::string_view token) {
    token.remove_prefix(token[1] == '-' ? 2 : 1);
    return token.substr(0, token.find('='));
  };
  for (size_t i = 1; i < args.size(); ++i) {
    const absl::string_view token = args[i];
    if (token == "--") break;
    if (token.size() < 2 || token[0] != '-') continue;
    const absl::string_view name = flag_name(token);
    if (name == "flagfile" || name == "fromenv" || name == "tryfromenv" ||
        name == "undefok") {
      return std::nullopt;
    }
  }
  for (size_t i = 1; i < args.size(); ++i) {
    const absl::string_view token = args[i];
    if (token == "--") break;
    if (token.size() < 2 || token[0] != '-') continue;
    const absl::string_view name = flag_name(token);
    std::optional<absl::string_view> value;
    if (const size_t eq = token.find('='); eq != absl::string_view::npos) {
      value = token.substr(eq + 1);
    }
    // absl's usage flags (--help, --helpon=...) are handled by
    // stylemotion::ParseCommandLine, outside the registry.
    if (name == "help" || name == "helpfull" || name == "helpshort" ||
        name == "helppackage" || name == "version" ||
        name == "only_check_args" || name == "helpon" || name == "helpmatch") {
      continue;
    }
    absl::CommandLineFlag* flag = absl::FindCommandLineFlag(name);
    if (flag == nullptr && absl::StartsWith(name, "no")) {
      absl::CommandLineFlag* negated =
          absl::FindCommandLineFlag(name.substr(2));
      if (negated != nullptr && negated->IsOfType<bool>()) {
        if (!value) continue;
        return absl::StrCat("--", name, "=", *value,
                            ": the negative form of --", name.substr(2),
                            " takes no value");
      }
    }
    if (flag == nullptr) {
      return absl::StrCat("unknown flag --", name, " (see --help)");
    }
    if (!value) {
      if (flag->IsOfType<bool>()) continue;
      if (i + 1 >= args.size()) {
        return absl::StrCat("--", name, " needs a value");
      }
      value = absl::string_view(args[++i]);
    }
    std::string error;
    if (!flag->ParseFrom(*value, &error)) {
      return absl::StrCat("--", name, "=", *value, ": ", error);
    }
  }
  return std::nullopt;
}

}  // namespace stylemotion::client
