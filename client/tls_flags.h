// The --tls, --tls_ca_file, --tls_cert_file and --tls_key_file flags of the
// client tools (`stylemotion`, `stylemotion-loadtest`), defined once.
#ifndef STYLEMOTION_CLIENT_TLS_FLAGS_H_
#define STYLEMOTION_CLIENT_TLS_FLAGS_H_

#include <grpcpp/security/credentials.h>

#include <memory>

#include "absl/status/statusor.h"

namespace stylemotion::client {

// MakeChannelCredentials (tls_credentials.h) of the flags' files.
absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>>
ChannelCredentialsFromFlags();

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_TLS_FLAGS_H_
