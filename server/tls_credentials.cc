#include "server/tls_credentials.h"

#include <fcntl.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/security/tls_certificate_provider.h>
#include <grpcpp/security/tls_credentials_options.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "common/file_util.h"
#include "common/pem_files.h"
#include "common/status_macros.h"

namespace stylemotion::server {
namespace {

// The TLS files as gRPC gets them: the key and chain in one text (so one
// swap replaces both), and the client CAs.
struct CheckedTls {
  std::string identity;
  std::string client_ca;
  std::string summary;
  int64_t expiry_unix_seconds = 0;
};

absl::StatusOr<CheckedTls> ReadAndCheck(const ServerTlsFiles& files) {
  absl::StatusOr<PemKeyCertPair> pair = ReadCertificateAndKey(
      files.cert_file, "tls_cert_file", files.key_file, "tls_key_file");
  if (!pair.ok()) return pair.status();
  CheckedTls checked;
  // OpenSSL's PEM readers skip blocks of other kinds, so gRPC finds the key
  // and the chain in the same text.
  checked.identity = absl::StrCat(pair->private_key,
                                  pair->private_key.back() == '\n' ? "" : "\n",
                                  pair->certificate_chain);
  checked.summary = std::move(pair->summary);
  checked.expiry_unix_seconds = pair->not_after_unix_seconds;
  if (!files.client_ca_file.empty()) {
    absl::StatusOr<std::string> ca =
        ReadCaCertificates(files.client_ca_file, "tls_client_ca_file");
    if (!ca.ok()) return ca.status();
    checked.client_ca = *std::move(ca);
  }
  return checked;
}

// The path through which gRPC opens the in-memory file behind `fd`.
std::string FdPath(int fd) { return absl::StrCat("/proc/self/fd/", fd); }

absl::Status ErrnoError(int error, const std::string& what) {
  return absl::InternalError(
      absl::StrCat("TLS: ", what, " failed: ", std::strerror(error)));
}

// Closes `fd` and returns the error `what` left in errno.
absl::Status CloseAfter(int fd, const std::string& what) {
  const int error = errno;
  close(fd);
  return ErrnoError(error, what);
}

// gRPC reads the files by path: make sure that path reaches them here.
absl::Status CheckReachable(int fd, const std::string& contents) {
  absl::StatusOr<std::string> read = ReadSmallFile(FdPath(fd));
  if (!read.ok() || *read != contents) {
    return absl::FailedPreconditionError(absl::StrCat(
        "TLS needs /proc/self/fd to hand gRPC the checked files, and ",
        FdPath(fd),
        read.ok() ? " reads back something else" : " cannot be read: ",
        read.ok() ? "" : read.status().message()));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateTlsFlags(const ServerTlsFiles& files) {
  if (files.cert_file.empty() != files.key_file.empty()) {
    return absl::InvalidArgumentError(
        "--tls_cert_file and --tls_key_file go together: give both for TLS, "
        "or neither for plaintext");
  }
  if (files.cert_file.empty() && !files.client_ca_file.empty()) {
    return absl::InvalidArgumentError(
        "--tls_client_ca_file needs --tls_cert_file and --tls_key_file: "
        "client certificates are checked only over TLS");
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<ServerCredentialsSource>>
ServerCredentialsSource::Create(const ServerTlsFiles& files) {
  if (absl::Status flags = ValidateTlsFlags(files); !flags.ok()) return flags;
  std::unique_ptr<ServerCredentialsSource> source(
      new ServerCredentialsSource());
  source->files_ = files;
  if (files.cert_file.empty()) {
    source->credentials_ = grpc::InsecureServerCredentials();
    return source;
  }
  absl::StatusOr<CheckedTls> checked = ReadAndCheck(files);
  if (!checked.ok()) return checked.status();

  std::string identity_path, client_ca_path;
  {
    absl::MutexLock lock(&source->mu_);
    // Makes the in-memory file of `contents` into *fd (the destructor closes
    // it, on errors too) and returns the path gRPC opens it by.
    const auto make_reachable = [&source](
                                    const std::string& contents,
                                    int* fd) -> absl::StatusOr<std::string> {
      absl::StatusOr<int> made = source->MakeFile(contents);
      if (!made.ok()) return made.status();
      *fd = *made;
      RETURN_IF_ERROR(CheckReachable(*fd, contents));
      return FdPath(*fd);
    };
    absl::StatusOr<std::string> identity =
        make_reachable(checked->identity, &source->identity_fd_);
    if (!identity.ok()) return identity.status();
    identity_path = *std::move(identity);
    if (source->mutual_tls()) {
      absl::StatusOr<std::string> client_ca =
          make_reachable(checked->client_ca, &source->client_ca_fd_);
      if (!client_ca.ok()) return client_ca.status();
      client_ca_path = *std::move(client_ca);
    }
    source->identity_ = std::move(checked->identity);
    source->client_ca_ = std::move(checked->client_ca);
    source->summary_ = std::move(checked->summary);
    source->expiry_unix_seconds_ = checked->expiry_unix_seconds;
  }
  // Reads the files once here, then every kTlsRefreshSeconds on its thread.
  source->provider_ =
      std::make_shared<grpc::experimental::FileWatcherCertificateProvider>(
          identity_path, identity_path, client_ca_path, kTlsRefreshSeconds);
  grpc::experimental::TlsServerCredentialsOptions options(source->provider_);
  options.watch_identity_key_cert_pairs();
  if (source->mutual_tls()) {
    options.watch_root_certs();
    options.set_cert_request_type(
        GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  } else {
    options.set_cert_request_type(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  }
  source->credentials_ = grpc::experimental::TlsServerCredentials(options);
  if (source->credentials_ == nullptr) {
    return absl::InternalError("TLS: gRPC made no server credentials");
  }
  return source;
}

ServerCredentialsSource::~ServerCredentialsSource() {
  credentials_.reset();
  provider_.reset();
  absl::MutexLock lock(&mu_);
  if (identity_fd_ >= 0) close(identity_fd_);
  if (client_ca_fd_ >= 0) close(client_ca_fd_);
}

std::string ServerCredentialsSource::certificate_summary() const {
  absl::MutexLock lock(&mu_);
  return summary_;
}

int64_t ServerCredentialsSource::certificate_expiry_unix_seconds() const {
  absl::MutexLock lock(&mu_);
  return expiry_unix_seconds_;
}

absl::StatusOr<std::string> ServerCredentialsSource::Reload() {
  if (!tls()) {
    return absl::FailedPreconditionError(
        "the server listens in plaintext: no TLS files to reload");
  }
  // One reload at a time. The files are read and checked outside mu_, which
  // /metrics scrapes take for the expiry: a slow mount must not stall them.
  absl::MutexLock reload_lock(&reload_mu_);
  absl::StatusOr<CheckedTls> checked = ReadAndCheck(files_);
  if (!checked.ok()) return checked.status();
  absl::MutexLock lock(&mu_);

  // Every new file is made before any is swapped in, so a failure to make
  // one changes nothing.
  int identity = -1, client_ca = -1;
  if (checked->identity != identity_) {
    absl::StatusOr<int> made = MakeFile(checked->identity);
    if (!made.ok()) return made.status();
    identity = *made;
  }
  if (mutual_tls() && checked->client_ca != client_ca_) {
    absl::StatusOr<int> made = MakeFile(checked->client_ca);
    if (!made.ok()) {
      if (identity >= 0) close(identity);
      return made.status();
    }
    client_ca = *made;
  }
  // dup3 onto a descriptor of ours fails only for bad arguments. It is atomic:
  // an open of the path gets the old file or the new one. What is swapped in
  // is recorded at once, so the state says what gRPC reads whatever fails.
  if (identity >= 0) {
    const int swapped = dup3(identity, identity_fd_, O_CLOEXEC);
    const int error = errno;
    close(identity);
    if (swapped < 0) {
      if (client_ca >= 0) close(client_ca);
      return ErrnoError(error, "dup3");
    }
    identity_ = std::move(checked->identity);
    summary_ = std::move(checked->summary);
    expiry_unix_seconds_ = checked->expiry_unix_seconds;
  }
  if (client_ca >= 0) {
    const int swapped = dup3(client_ca, client_ca_fd_, O_CLOEXEC);
    const int error = errno;
    close(client_ca);
    if (swapped < 0) return ErrnoError(error, "dup3");
    client_ca_ = std::move(checked->client_ca);
  }
  return summary_;
}

absl::StatusOr<int> ServerCredentialsSource::MakeFile(
    const std::string& contents) {
  const int fd = memfd_create("stylemotion-tls", MFD_CLOEXEC);
  if (fd < 0) return ErrnoError(errno, "memfd_create");
  size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n =
        write(fd, contents.data() + written, contents.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return CloseAfter(fd, "writing the in-memory TLS file");
    if (n == 0) {
      close(fd);
      return absl::InternalError("TLS: the in-memory file took no bytes");
    }
    written += static_cast<size_t>(n);
  }
  // gRPC compares modification times in whole seconds.
  last_file_seconds_ = std::max<int64_t>(
      static_cast<int64_t>(std::time(nullptr)), last_file_seconds_ + 1);
  const timespec times[2] = {{static_cast<time_t>(last_file_seconds_), 0},
                             {static_cast<time_t>(last_file_seconds_), 0}};
  if (futimens(fd, times) != 0) return CloseAfter(fd, "futimens");
  return fd;
}

}  // namespace stylemotion::server
