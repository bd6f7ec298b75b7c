// Whole-file writes that never leave a half-written file behind, and reads of
// small files.
#ifndef STYLEMOTION_COMMON_FILE_UTIL_H_
#define STYLEMOTION_COMMON_FILE_UTIL_H_

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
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

// How a whole-file write failed: the step ("create", "write", "sync",
// "close", "rename"), the file it was working on and errno.
struct FileWriteError {
  std::string step;
  std::string file;
  int error = 0;
};

// The one whole-file writer. Writes `contents` to a temporary file next to
// the target (target + ".tmp", or with `unique_temp` ".tmp.<pid>.<n>" so that
// concurrent writers do not share one), with `durable` syncs it, renames it
// onto the target and syncs the folder, so readers see the old file or the
// new one, never a partial one. The target is `path`, or for a symlink the
// file it names (RenameTargetOf). A special file (IsSpecialFile) is written
// in place. On failure the temporary is removed and the error returned.
inline std::optional<FileWriteError> WriteWholeFile(const std::string& path,
                                                    absl::string_view contents,
                                                    bool durable,
                                                    bool unique_temp) {
  auto write_all =
      [&](const std::string& name) -> std::optional<FileWriteError> {
    const int fd =
        ::open(name.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return FileWriteError{"create", name, errno};
    size_t done = 0;
    while (done < contents.size()) {
      const ssize_t n =
          ::write(fd, contents.data() + done, contents.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const int error = errno;
        ::close(fd);
        return FileWriteError{"write", name, error};
      }
      done += static_cast<size_t>(n);
    }
    if (durable && ::fsync(fd) != 0) {
      const int error = errno;
      ::close(fd);
      return FileWriteError{"sync", name, error};
    }
    if (::close(fd) != 0) return FileWriteError{"close", name, errno};
    return std::nullopt;
  };
  if (IsSpecialFile(path)) return write_all(path);
  const std::string target = RenameTargetOf(path);
  static std::atomic<uint64_t> counter{0};
  const std::string tmp =
      unique_temp ? absl::StrCat(target, ".tmp.", ::getpid(), ".", counter++)
                  : target + ".tmp";
  if (std::optional<FileWriteError> e = write_all(tmp)) {
    ::unlink(tmp.c_str());
    return e;
  }
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    return FileWriteError{"rename", tmp, error};
  }
  if (durable) {  // best effort: make the rename itself durable
    const size_t slash = target.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "."
                            : slash == 0               ? "/"
                                         : target.substr(0, slash);
    const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir_fd >= 0) {
      ::fsync(dir_fd);
      ::close(dir_fd);
    }
  }
  return std::nullopt;
}

// WriteWholeFile for outputs (reports, BVH, PNG): not synced, UNAVAILABLE
// naming the file and the system error; a full disk is one.
inline absl::Status WriteFileAtomically(const std::string& path,
                                        absl::string_view contents) {
  const std::optional<FileWriteError> e =
      WriteWholeFile(path, contents, /*durable=*/false, /*unique_temp=*/false);
  if (!e) return absl::OkStatus();
  if (e->step == "rename") {
    return absl::UnavailableError(absl::StrCat("cannot rename ", e->file,
                                               " to ", RenameTargetOf(path),
                                               ": ", std::strerror(e->error)));
  }
  return absl::UnavailableError(
      absl::StrCat(e->step == "create" ? "cannot create " : "cannot write ",
                   e->file, ": ", std::strerror(e->error)));
}

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_FILE_UTIL_H_
