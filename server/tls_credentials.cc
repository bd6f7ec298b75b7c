#include "server/tls_credentials.h"

#include <grpcpp/security/server_credentials.h>

#include <utility>

#include "absl/status/status.h"
#include "models/base/pem_files.h"

namespace stylemotion::server {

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

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const ServerTlsFiles& files) {
  if (absl::Status flags = ValidateTlsFlags(files); !flags.ok()) return flags;
  if (files.cert_file.empty()) return grpc::InsecureServerCredentials();
  absl::StatusOr<PemKeyCertPair> pair = ReadCertificateAndKey(
      files.cert_file, "tls_cert_file", files.key_file, "tls_key_file");
  if (!pair.ok()) return pair.status();

  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back(
      {std::move(pair->private_key), std::move(pair->certificate_chain)});
  if (!files.client_ca_file.empty()) {
    absl::StatusOr<std::string> ca =
        ReadCaCertificates(files.client_ca_file, "tls_client_ca_file");
    if (!ca.ok()) return ca.status();
    options.pem_root_certs = *std::move(ca);
    options.client_certificate_request =
        GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(options);
}

}  // namespace stylemotion::server
