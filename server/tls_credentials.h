// The listening port's credentials: plaintext, TLS from a PEM certificate chain
// and key, or mutual TLS that also requires a client certificate signed by a
// given CA. Files are read and sanity-checked here, so a wrong path or file
// fails the start with a message naming it, not gRPC's "cannot listen".
#ifndef STYLEMOTION_SERVER_TLS_CREDENTIALS_H_
#define STYLEMOTION_SERVER_TLS_CREDENTIALS_H_

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace stylemotion::server {

struct ServerTlsFiles {
  std::string cert_file;       // PEM certificate chain, server's first
  std::string key_file;        // PEM private key of that certificate
  std::string client_ca_file;  // PEM CA certificates; set: mutual TLS
};

// Insecure credentials when every file is empty. INVALID_ARGUMENT naming the
// flag when a certificate comes without its key (or the reverse), a client CA
// without a certificate, or a file holds no PEM block of the kind expected;
// NOT_FOUND when a file cannot be read.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const ServerTlsFiles& files);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_TLS_CREDENTIALS_H_
