// The listening port's credentials: plaintext, TLS from a PEM certificate chain
// and key, or mutual TLS that also requires a client certificate signed by a
// given CA. Files are read and sanity-checked here, so a wrong path or file
// fails the start with a message naming it, not gRPC's "cannot listen".
//
// TLS files can be renewed while the server runs (Reload, main.cc on SIGHUP):
// the checked contents are kept in anonymous in-memory files that gRPC's file
// watcher re-reads every second, so new handshakes use renewed files within a
// second, connections already made keep theirs, and files that fail the
// checks never reach gRPC.
#ifndef STYLEMOTION_SERVER_TLS_CREDENTIALS_H_
#define STYLEMOTION_SERVER_TLS_CREDENTIALS_H_

#include <grpcpp/security/server_credentials.h>
#include <grpcpp/security/tls_certificate_provider.h>

#include <cstdint>
#include <memory>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"

namespace stylemotion::server {

struct ServerTlsFiles {
  std::string cert_file;       // PEM certificate chain, server's first
  std::string key_file;        // PEM private key of that certificate
  std::string client_ca_file;  // PEM CA certificates; set: mutual TLS
};

// INVALID_ARGUMENT when a certificate comes without its key (or the reverse),
// or a client CA without a certificate; checks only which files are given.
absl::Status ValidateTlsFlags(const ServerTlsFiles& files);

// How often gRPC looks at the in-memory copies: the most a Reload waits to
// reach new handshakes.
inline constexpr unsigned int kTlsRefreshSeconds = 1;

class ServerCredentialsSource {
 public:
  // Insecure credentials when every file is empty. ValidateTlsFlags' errors,
  // and ReadCertificateAndKey's and ReadCaCertificates'
  // (common/pem_files.h): each names the flag and the file. INTERNAL when
  // the in-memory files cannot be made.
  static absl::StatusOr<std::unique_ptr<ServerCredentialsSource>> Create(
      const ServerTlsFiles& files);
  ~ServerCredentialsSource();

  ServerCredentialsSource(const ServerCredentialsSource&) = delete;
  ServerCredentialsSource& operator=(const ServerCredentialsSource&) = delete;

  // For grpc::ServerBuilder::AddListeningPort. Neither they nor a server built
  // with them may outlive this object: gRPC's core holds its own reference to
  // the file watcher, which would go on reading the closed files' paths.
  const std::shared_ptr<grpc::ServerCredentials>& credentials() const {
    return credentials_;
  }
  bool tls() const { return !files_.cert_file.empty(); }
  bool mutual_tls() const { return !files_.client_ca_file.empty(); }

  // The certificate in use: "CN=..., valid until ...", and its expiry in Unix
  // seconds (0 for plaintext).
  std::string certificate_summary() const;
  int64_t certificate_expiry_unix_seconds() const;

  // Reads the files given at Create again and runs the same checks: when they
  // pass, handshakes from within kTlsRefreshSeconds on use them (unchanged
  // files change nothing) and the new certificate's summary is returned;
  // otherwise the checks' error, and the credentials in use stay. Connections
  // made before keep the certificate and the client CA they were made with.
  // FAILED_PRECONDITION for a plaintext server. Calls are serialised.
  absl::StatusOr<std::string> Reload();

 private:
  ServerCredentialsSource() = default;

  // A new in-memory file holding `contents`, with a modification time a whole
  // second after the last one made: gRPC reads the key and the certificate
  // chain through two opens of one path and retries when the path's time
  // moved between them, so with distinct times it never pairs an old key
  // with a new certificate. The caller owns the descriptor.
  absl::StatusOr<int> MakeFile(const std::string& contents)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  ServerTlsFiles files_;
  std::shared_ptr<grpc::ServerCredentials> credentials_;
  // Re-reads the in-memory files; null for plaintext.
  std::shared_ptr<grpc::experimental::FileWatcherCertificateProvider> provider_;
  absl::Mutex reload_mu_ ABSL_ACQUIRED_BEFORE(mu_);  // one Reload at a time
  mutable absl::Mutex mu_;
  int identity_fd_ ABSL_GUARDED_BY(mu_) = -1;   // key, then chain
  int client_ca_fd_ ABSL_GUARDED_BY(mu_) = -1;  // mutual TLS only
  int64_t last_file_seconds_ ABSL_GUARDED_BY(mu_) = 0;
  std::string identity_ ABSL_GUARDED_BY(mu_), client_ca_ ABSL_GUARDED_BY(mu_);
  std::string summary_ ABSL_GUARDED_BY(mu_);
  int64_t expiry_unix_seconds_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_TLS_CREDENTIALS_H_
