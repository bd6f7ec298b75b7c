// Whole-file writes that never leave a half-written file behind, and reads of
// small files.
#ifndef STYLEMOTION_MODELS_BASE_FILE_UTIL_H_
#define STYLEMOTION_MODELS_BASE_FILE_UTIL_H_

#include <sys/stat.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace stylemotion {

// Whether `path` exists (following symlinks) and is neither a regular file
// nor a directory: a pipe, a device, /dev/stdout. Renaming a new file onto it
// would replace it (as root, even a device node).
inline bool IsSpecialFile(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) &&
         !S_ISDIR(st.st_mode);
}

// The file a whole-file write of `path` replaces: `path`, or for a symlink the
// file it names (so the link stays a link), created if the link dangles.
inline std::string RenameTargetOf(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_symlink(path, error)) return path;
  std::filesystem::path resolved = std::filesystem::canonical(path, error);
  if (error) {  // a dangling link
    error.clear();
    const std::filesystem::path named =
        std::filesystem::read_symlink(path, error);
    resolved = named.is_absolute()
                   ? named
                   : std::filesystem::path(path).parent_path() / named;
  }
  return error ? path : resolved.string();
}

// The whole of a small file (a certificate, a key), at most `max_bytes`:
// NOT_FOUND when it cannot be opened, INVALID_ARGUMENT when it is not a regular
// file or is larger; each message names `path`.
inline absl::StatusOr<std::string> ReadSmallFile(const std::string& path,
                                                 int64_t max_bytes = 1 << 20) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) {
    return absl::NotFoundError(
        absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  if (!S_ISREG(st.st_mode)) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, " is not a regular file"));
  }
  if (st.st_size > max_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, " has ", st.st_size, " bytes, more than ", max_bytes));
  }
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    return absl::NotFoundError(
        absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  std::string contents(static_cast<size_t>(st.st_size), '\0');
  const size_t read = std::fread(contents.data(), 1, contents.size(), file);
  const bool failed = std::ferror(file) != 0;
  std::fclose(file);
  if (failed) {
    return absl::NotFoundError(
        absl::StrCat("cannot read ", path, ": ", std::strerror(errno)));
  }
  contents.resize(read);
  return contents;
}

// A PEM file (a certificate, a key) that `flag` names, or why it is not one:
// ReadSmallFile's errors, or INVALID_ARGUMENT when it holds no `marker` line
// ("-----BEGIN CERTIFICATE-----"); `kind` names what was expected. Messages
// start with "--flag: ".
inline absl::StatusOr<std::string> ReadPemFile(const std::string& path,
                                               absl::string_view flag,
                                               absl::string_view marker,
                                               absl::string_view kind) {
  absl::StatusOr<std::string> pem = ReadSmallFile(path);
  if (!pem.ok()) {
    return absl::Status(pem.status().code(),
                        absl::StrCat("--", flag, ": ", pem.status().message()));
  }
  if (pem->find(marker.data(), 0, marker.size()) == std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat("--",
                                                   flag,
                                                   ": ",
                                                   path,
                                                   " holds no PEM ",
                                                   kind,
                                                   " (no '",
                                                   marker,
                                                   "' line)"));
  }
  return pem;
}

// Writes `contents` to `path + ".tmp"` and renames it onto `path`, so readers
// see the old file or the new one, never a partial one. A symlink is written
// through (RenameTargetOf); a special file (IsSpecialFile) is written in
// place. On failure the temporary is removed and the status (UNAVAILABLE)
// names the file and the system error; a full disk is one.
inline absl::Status WriteFileAtomically(const std::string& path,
                                        absl::string_view contents) {
  auto write_all = [&contents](const std::string& name) -> absl::Status {
    std::FILE* file = std::fopen(name.c_str(), "wb");
    if (file == nullptr) {
      return absl::UnavailableError(
          absl::StrCat("cannot create ", name, ": ", std::strerror(errno)));
    }
    // A full disk shows in fwrite, fflush or fclose, depending on buffering.
    const bool written =
        std::fwrite(contents.data(), 1, contents.size(), file) ==
            contents.size() &&
        std::fflush(file) == 0;
    const int write_error = errno;
    const bool closed = std::fclose(file) == 0;
    if (!written || !closed) {
      return absl::UnavailableError(
          absl::StrCat("cannot write ",
                       name,
                       ": ",
                       std::strerror(written ? errno : write_error)));
    }
    return absl::OkStatus();
  };
  if (IsSpecialFile(path)) return write_all(path);
  const std::string target = RenameTargetOf(path);
  const std::string tmp = target + ".tmp";
  if (absl::Status s = write_all(tmp); !s.ok()) {
    std::remove(tmp.c_str());
    return s;
  }
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const int error = errno;
    std::remove(tmp.c_str());
    return absl::UnavailableError(absl::StrCat(
        "cannot rename ", tmp, " to ", target, ": ", std::strerror(error)));
  }
  return absl::OkStatus();
}

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_BASE_FILE_UTIL_H_
