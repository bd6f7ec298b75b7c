// Usage text and --help for the project's binaries. abseil's --help lists only
// flags defined in a file named after the binary (stylemotion-server.cc);
// ours live in main.cc and *_main.cc, so each binary names its own file. And
// abseil 20220623's ParseCommandLine exits with 1 after printing the help a
// user asked for, which scripts read as a failure; ParseCommandLine below
// exits with 0 instead.
#ifndef STYLEMOTION_COMMON_PROGRAM_USAGE_H_
#define STYLEMOTION_COMMON_PROGRAM_USAGE_H_

#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "absl/flags/internal/parse.h"
#include "absl/flags/internal/usage.h"
#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/strings/match.h"
#include "absl/strings/string_view.h"
#include "common/version.h"

namespace stylemotion {

// Call once, before ParseCommandLine below, with the main file's __FILE__
// and those of any shared files of flags the binary links: --help then lists
// the flags those files define.
inline void SetProgramUsage(absl::string_view message, const char* main_file,
                            std::vector<std::string> flag_files = {}) {
  absl::SetProgramUsageMessage(message);
  absl::FlagsUsageConfig config;
  flag_files.push_back(main_file);
  config.contains_help_flags = [files = std::move(flag_files)](
                                   absl::string_view flag_file) {
    for (const std::string& file : files) {
      if (absl::EndsWith(flag_file, file) || absl::EndsWith(file, flag_file))
        return true;
    }
    return false;
  };
  // abseil's default says only whether NDEBUG was set when abseil was built.
  config.version_string = [] {
    return std::string("StyleMotion " STYLEMOTION_VERSION "\n");
  };
  absl::SetFlagsUsageConfig(config);
}

// absl::ParseCommandLine, except that --help, --helpfull, --version and the
// other usage flags exit with 0 once they have printed what was asked for
// (abseil's own exit code for help is 1). Bad flags still exit with 1.
inline std::vector<char*> ParseCommandLine(int argc, char* argv[]) {
  namespace fi = absl::flags_internal;
  std::vector<char*> positional = fi::ParseCommandLineImpl(
      argc, argv, fi::ArgvListAction::kRemoveParsedArgs,
      fi::UsageFlagsAction::kIgnoreUsage,
      fi::OnUndefinedFlag::kAbortIfUndefined);
  if (fi::HandleUsageFlags(std::cout, absl::ProgramUsageMessage()) != -1) {
    std::exit(0);
  }
  return positional;
}

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_PROGRAM_USAGE_H_
