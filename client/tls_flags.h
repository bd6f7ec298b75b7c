// The connection flags of the client tools (`stylemotion`,
// `stylemotion-loadtest`), defined once: --tls, --tls_ca_file,
// --tls_cert_file, --tls_key_file, --tls_server_name and --auth_token_file.
#ifndef STYLEMOTION_CLIENT_TLS_FLAGS_H_
#define STYLEMOTION_CLIENT_TLS_FLAGS_H_

#include <grpcpp/security/credentials.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace stylemotion::client {

// MakeChannelCredentials (tls_credentials.h) of the flags' files.
absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>>
ChannelCredentialsFromFlags();

// --tls_server_name (ClientOptions::tls_server_name).
std::string TlsServerNameFromFlags();

// --auth_token_file's first line, else $STYLEMOTION_AUTH_TOKEN, else ""
// (ClientOptions::bearer_token); INVALID_ARGUMENT for a file without one.
absl::StatusOr<std::string> BearerTokenFromFlags();

// The file that defines the flags, for SetProgramUsage (so --help lists them).
const char* TlsFlagsFile();

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_TLS_FLAGS_H_
