// The --tls, --tls_ca_file, --tls_cert_file, --tls_key_file and
// --tls_server_name flags of the client tools (`stylemotion`,
// `stylemotion-loadtest`), defined once.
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

// The file that defines the flags, for SetProgramUsage (so --help lists them).
const char* TlsFlagsFile();

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_TLS_FLAGS_H_
