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
#include "models/base/pem_files.h"

namespace stylemotion::server {
namespace {

// The TLS files as gRPC gets them: the key and chain in one text (so one
// Publish swaps both), and the client CAs.
struct CheckedTls {
  std::string identity;
  std::string client_ca;
  std::string summary;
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
  if (!files.client_ca_file.empty()) {
    absl::StatusOr<std::string> ca =
        ReadCaCertificates(files.client_ca_file, "tls_client_ca_file");
    if (!ca.ok()) return ca.status();
    checked.client_ca = *std::move(ca);
  }
  return checked;
}

std::string FdPath(int fd) { return absl::StrCat("/proc/self/fd/", fd); }

absl::Status Errno(const char* what) {
  return absl::InternalError(
      absl::StrCat("TLS: ", what, " failed: ", std::strerror(errno)));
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
    if (absl::Status s =
            source->Publish(checked->identity, &source->identity_fd_);
        !s.ok()) {
      return s;
    }
    identity_path = FdPath(source->identity_fd_);
    if (source->mutual_tls()) {
      if (absl::Status s =
              source->Publish(checked->client_ca, &source->client_ca_fd_);
          !s.ok()) {
        return s;
      }
      client_ca_path = FdPath(source->client_ca_fd_);
    }
    source->identity_ = std::move(checked->identity);
    source->client_ca_ = std::move(checked->client_ca);
    source->summary_ = std::move(checked->summary);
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
  // The watcher's thread reads the files until the provider goes.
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

absl::StatusOr<std::string> ServerCredentialsSource::Reload() {
  if (!tls()) {
    return absl::FailedPreconditionError(
        "the server listens in plaintext: no TLS files to reload");
  }
  absl::StatusOr<CheckedTls> checked = ReadAndCheck(files_);
  if (!checked.ok()) return checked.status();
  absl::MutexLock lock(&mu_);
  if (checked->identity != identity_) {
    if (absl::Status s = Publish(checked->identity, &identity_fd_); !s.ok())
      return s;
    identity_ = std::move(checked->identity);
  }
  if (mutual_tls() && checked->client_ca != client_ca_) {
    if (absl::Status s = Publish(checked->client_ca, &client_ca_fd_); !s.ok())
      return s;
    client_ca_ = std::move(checked->client_ca);
  }
  summary_ = std::move(checked->summary);
  return summary_;
}

absl::Status ServerCredentialsSource::Publish(const std::string& contents,
                                              int* fd) {
  const int fresh = memfd_create("stylemotion-tls", MFD_CLOEXEC);
  if (fresh < 0) return Errno("memfd_create");
  size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n =
        write(fresh, contents.data() + written, contents.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      close(fresh);
      return Errno("writing the in-memory TLS file");
    }
    written += static_cast<size_t>(n);
  }
  // gRPC compares modification times in whole seconds.
  last_published_seconds_ = std::max<int64_t>(
      static_cast<int64_t>(std::time(nullptr)), last_published_seconds_ + 1);
  const timespec times[2] = {{static_cast<time_t>(last_published_seconds_), 0},
                             {static_cast<time_t>(last_published_seconds_), 0}};
  if (futimens(fresh, times) != 0) {
    close(fresh);
    return Errno("futimens");
  }
  if (*fd < 0) {
    *fd = fresh;
    return absl::OkStatus();
  }
  // Atomic: an open of *fd's path gets the old file or the new one.
  if (dup3(fresh, *fd, O_CLOEXEC) < 0) {
    close(fresh);
    return Errno("dup3");
  }
  close(fresh);
  return absl::OkStatus();
}

}  // namespace stylemotion::server
