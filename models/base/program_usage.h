// Usage text and --help for the project's binaries. abseil's --help lists only
// flags defined in a file named after the binary (stylemotion-server.cc);
// ours live in main.cc and *_main.cc, so each binary names its own file.
#ifndef STYLEMOTION_MODELS_BASE_PROGRAM_USAGE_H_
#define STYLEMOTION_MODELS_BASE_PROGRAM_USAGE_H_

#include <string>

#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/strings/match.h"
#include "absl/strings/string_view.h"

namespace stylemotion {

// Call once, before absl::ParseCommandLine, with the main file's __FILE__:
// --help then lists the flags that file defines.
inline void SetProgramUsage(absl::string_view message, const char* main_file) {
  absl::SetProgramUsageMessage(message);
  absl::FlagsUsageConfig config;
  config.contains_help_flags = [file = std::string(main_file)](
                                   absl::string_view flag_file) {
    return absl::EndsWith(flag_file, file) || absl::EndsWith(file, flag_file);
  };
  absl::SetFlagsUsageConfig(config);
}

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_BASE_PROGRAM_USAGE_H_
