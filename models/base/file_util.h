// Whole-file writes that never leave a half-written file behind.
#ifndef STYLEMOTION_MODELS_BASE_FILE_UTIL_H_
#define STYLEMOTION_MODELS_BASE_FILE_UTIL_H_

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace stylemotion {

// Writes `contents` to `path + ".tmp"` and renames it onto `path`, so readers
// see the old file or the new one, never a partial one. On failure the
// temporary is removed and the status (UNAVAILABLE) names the file and the
// system error.
inline absl::Status WriteFileAtomically(const std::string& path,
                                        absl::string_view contents) {
  const std::string tmp = path + ".tmp";
  std::FILE* file = std::fopen(tmp.c_str(), "wb");
  if (file == nullptr) {
    return absl::UnavailableError(
        absl::StrCat("cannot create ", tmp, ": ", std::strerror(errno)));
  }
  const bool wrote =
      std::fwrite(contents.data(), 1, contents.size(), file) == contents.size();
  const bool closed = std::fclose(file) == 0;
  if (!wrote || !closed) {
    std::remove(tmp.c_str());
    return absl::UnavailableError(absl::StrCat("cannot write ", tmp));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    std::remove(tmp.c_str());
    return absl::UnavailableError(absl::StrCat(
        "cannot rename ", tmp, " to ", path, ": ", std::strerror(error)));
  }
  return absl::OkStatus();
}

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_BASE_FILE_UTIL_H_
