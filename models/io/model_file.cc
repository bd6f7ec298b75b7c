#include "models/io/model_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "common/file_util.h"
#include "common/status_macros.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"
#include "models/io/model_checks.h"

namespace stylemotion {
namespace {

using model_file_internal::kValidating;
using model_file_internal::ValidateModelImpl;
using model_file_internal::WithPath;

// ---------------------------------------------------------------------------------
// Files.

// Removes the temporary file unless the write committed.
class TempFile {
 public:
  explicit TempFile(std::string path) : path_(std::move(path)) {}
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (fd_ >= 0) ::close(fd_);
    if (!committed_) ::unlink(path_.c_str());
  }
  const std::string& path() const { return path_; }
  int& fd() { return fd_; }
  void Commit() { committed_ = true; }

 private:
  std::string path_;
  int fd_ = -1;
  bool committed_ = false;
};

absl::Status WriteAll(int fd, absl::string_view bytes,
                      const std::string& path) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return absl::ErrnoToStatus(errno,
                                 absl::StrCat("cannot write '", path, "'"));
    }
    done += static_cast<size_t>(n);
  }
  return absl::OkStatus();
}

std::string DirectoryOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

absl::Status ValidateModel(const StyleModel& model) {
  return ValidateModelImpl(model, kValidating);
}

absl::Status WriteModelFile(const StyleModel& model, const std::string& path) {
  RETURN_IF_ERROR(WithPath(path, ValidateModel(model)));
  // Renaming onto a pipe or device would replace it (as root, even
  // /dev/null); a model file is a regular file.
  if (IsSpecialFile(path)) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": not a regular file; a model file is written as one"));
  }
  const std::string bytes = SerializeModelFile(model);
  const std::string target = RenameTargetOf(path);  // through a symlink

  static std::atomic<uint64_t> counter{0};
  TempFile temp(absl::StrCat(target, ".tmp.", ::getpid(), ".", counter++));
  temp.fd() = ::open(temp.path().c_str(),
                     O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (temp.fd() < 0) {
    return absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot create temporary file '",
                            temp.path(), "'"));
  }
  RETURN_IF_ERROR(WithPath(path, WriteAll(temp.fd(), bytes, temp.path())));
  if (::fsync(temp.fd()) != 0) {
    return absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot sync '", temp.path(), "'"));
  }
  const int fd = temp.fd();
  temp.fd() = -1;
  if (::close(fd) != 0) {
    return absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot close '", temp.path(), "'"));
  }
  if (std::rename(temp.path().c_str(), target.c_str()) != 0) {
    return absl::ErrnoToStatus(errno, absl::StrCat(path, ": cannot rename '",
                                                   temp.path(), "' onto it"));
  }
  temp.Commit();
  // Best effort: make the rename itself durable.
  const int dir_fd =
      ::open(DirectoryOf(target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
  return absl::OkStatus();
}

absl::StatusOr<StyleModel> ReadModelFile(const std::string& path) {
  if (path.empty()) {
    return absl::InvalidArgumentError("no model file given (empty path)");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    return absl::ErrnoToStatus(errno,
                               absl::StrCat(path, ": cannot open model file"));
  std::string bytes;
  absl::Status status;
  struct stat info;
  if (::fstat(fd, &info) != 0) {
    status = absl::ErrnoToStatus(
        errno, absl::StrCat(path, ": cannot stat model file"));
  } else if (S_ISDIR(info.st_mode)) {
    status = absl::InvalidArgumentError(
        absl::StrCat(path, ": is a directory, not a model file"));
  } else if (S_ISREG(info.st_mode) && info.st_size > INT_MAX) {
    // Refused before reading: a sparse 100 GB file must not be allocated.
    status = absl::DataLossError(absl::StrCat(
        path, ": is larger than 2 GiB; not a StyleMotion model file"));
  } else {
    if (S_ISREG(info.st_mode) && info.st_size > 0) bytes.reserve(info.st_size);
    char buffer[1 << 16];
    while (true) {
      const ssize_t n = ::read(fd, buffer, sizeof(buffer));
      if (n < 0) {
        if (errno == EINTR) continue;
        status = absl::ErrnoToStatus(
            errno, absl::StrCat(path, ": cannot read model file"));
        break;
      }
      if (n == 0) break;
      bytes.append(buffer, static_cast<size_t>(n));
      if (bytes.size() > static_cast<size_t>(INT_MAX)) {
        status = absl::DataLossError(absl::StrCat(
            path, ": is larger than 2 GiB; not a StyleMotion model file"));
        break;
      }
    }
  }
  ::close(fd);
  RETURN_IF_ERROR(status);
  absl::StatusOr<StyleModel> model = ParseModelFile(bytes);
  if (!model.ok()) return WithPath(path, model.status());
  return model;
}

absl::StatusOr<std::shared_ptr<const StyleModel>> ReadSharedModelFile(
    const std::string& path) {
  absl::StatusOr<StyleModel> model = ReadModelFile(path);
  if (!model.ok()) return model.status();
  return std::make_shared<const StyleModel>(*std::move(model));
}

}  // namespace stylemotion
