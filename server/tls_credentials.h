// The listening port's credentials: plaintext, TLS from a PEM certificate chain
// and key, or mutual TLS that also requires a client certificate signed by a
// given CA. Files are read and sanity-checked here, so a wrong path or file
// fails the start with a message naming it, not gRPC's "cannot listen".
#ifndef STYLEMOTION_SERVER_TLS_CREDENTIALS_H_
#define STYLEMOTION_SERVER_TLS_CREDENTIALS_H_

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace stylemotion::server {

struct ServerTlsFiles {
  std::string cert_file;       // PEM certificate chain, server's first
  std::string key_file;        // PEM private key of that certificate
  std::string client_ca_file;  // PEM CA certificates; set: mutual TLS
};

// INVALID_ARGUMENT when a certificate comes without its key (or the reverse),
// or a client CA without a certificate; checks only which files are given.
absl::Status ValidateTlsFlags(const ServerTlsFiles& files);

// Insecure credentials when every file is empty. ValidateTlsFlags' errors, and
// ReadCertificateAndKey's and ReadCaCertificates' (models/base/pem_files.h):
// each names the flag and the file.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const ServerTlsFiles& files);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_TLS_CREDENTIALS_H_
