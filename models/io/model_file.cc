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
  const std::optional<FileWriteError> e =
      WriteWholeFile(path, SerializeModelFile(model), /*durable=*/true,
                     /*unique_temp=*/true);
  if (!e) return absl::OkStatus();
  const std::string what =
      e->step == "create" ? "cannot create temporary file '" + e->file + "'"
      : e->step == "rename"
          ? "cannot rename '" + e->file + "' onto it"
          : absl::StrCat("cannot ", e->step, " '", e->file, "'");
  return absl::ErrnoToStatus(e->error, absl::StrCat(path, ": ", what));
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
