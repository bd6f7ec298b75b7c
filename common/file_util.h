// Whole-file writes that never leave a half-written file behind, and reads of
// small files.
#ifndef STYLEMOTION_COMMON_FILE_UTIL_H_
#define STYLEMOTION_COMMON_FILE_UTIL_H_

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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

// Whether a file can be created at `path` (its folder exists and may be
// written), for tools to check an output flag before long work rather than
// after: INVALID_ARGUMENT "--<flag>=<path>: cannot write in '<folder>' (...)".
inline absl::Status CheckCanCreateFile(absl::string_view flag,
                                       const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const std::string dir =
      slash == std::string::npos ? "." : path.substr(0, slash + 1);
  if (::access(dir.c_str(), W_OK) != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", flag, "=", path, ": cannot write in '", dir, "' (",
                     std::strerror(errno), ")"));
  }
  return absl::OkStatus();
}

// The whole of a small file (a certificate, a key), at most `max_bytes`:
// NOT_FOUND when it cannot be opened, INVALID_ARGUMENT when it is not a regular
// file or is larger, DATA_LOSS when reading fails; each message names `path`.
// Opened without blocking and checked on the descriptor it reads, so a pipe
// swapped in is refused, not waited on; read to its end, so a file that grew
// since it was looked at is read whole or refused as too large.
inline absl::StatusOr<std::string> ReadSmallFile(const std::string& path,
                                                 int64_t max_bytes = 1 << 20) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    return absl::NotFoundError(
        absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return absl::InvalidArgumentError(
        absl::StrCat(path, " is not a regular file"));
  }
  std::string contents;
  char buffer[8192];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      return absl::DataLossError(
          absl::StrCat("cannot read ", path, ": ", std::strerror(error)));
    }
    if (n == 0) break;
    contents.append(buffer, static_cast<size_t>(n));
    if (static_cast<int64_t>(contents.size()) > max_bytes) {
      ::close(fd);
      return absl::InvalidArgumentError(
          absl::StrCat(path, " is larger than ", max_bytes, " bytes"));
    }
  }
  ::close(fd);
  return contents;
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
    const bool written = std::fwrite(contents.data(), 1, contents.size(),
                                     file) == contents.size() &&
                         std::fflush(file) == 0;
    const int write_error = errno;
    const bool closed = std::fclose(file) == 0;
    if (!written || !closed) {
      return absl::UnavailableError(
          absl::StrCat("cannot write ", name, ": ",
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

#endif  // STYLEMOTION_COMMON_FILE_UTIL_H_
