// Channel credentials for a server that listens with TLS: the server is checked
// against a CA file (or the system's roots) and, for mutual TLS, the client
// presents its own certificate. Used by the CLI and the load tester; an
// embedding application may build its own grpc::ChannelCredentials instead
// and pass them in ClientOptions.
#ifndef STYLEMOTION_CLIENT_TLS_CREDENTIALS_H_
#define STYLEMOTION_CLIENT_TLS_CREDENTIALS_H_

#include <grpcpp/security/credentials.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace stylemotion::client {

struct ClientTlsFiles {
  bool tls = false;       // implied by any file below
  std::string ca_file;    // PEM CA certificates to check the server against;
                          // empty: the system's roots
  std::string cert_file;  // PEM client certificate chain (mutual TLS)
  std::string key_file;   // its private key
};

// Plaintext credentials when no TLS is asked for. INVALID_ARGUMENT for a
// certificate without its key (or the reverse), and ReadCaCertificates' and
// ReadCertificateAndKey's errors (common/pem_files.h), which name the
// flag and the file.
absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>>
MakeChannelCredentials(const ClientTlsFiles& files);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_TLS_CREDENTIALS_H_
