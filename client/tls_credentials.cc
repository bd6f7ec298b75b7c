#include "client/tls_credentials.h"

#include <utility>

#include "absl/status/status.h"
#include "common/pem_files.h"

namespace stylemotion::client {

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>>
MakeChannelCredentials(const ClientTlsFiles& files) {
  const bool tls = files.tls || !files.ca_file.empty() ||
                   !files.cert_file.empty() || !files.key_file.empty();
  if (!tls) return grpc::InsecureChannelCredentials();
  if (files.cert_file.empty() != files.key_file.empty()) {
    return absl::InvalidArgumentError(
        "--tls_cert_file and --tls_key_file go together (a client "
        "certificate for mutual TLS and its key)");
  }
  grpc::SslCredentialsOptions options;
  if (!files.ca_file.empty()) {
    absl::StatusOr<std::string> ca =
        ReadCaCertificates(files.ca_file, "tls_ca_file");
    if (!ca.ok()) return ca.status();
    options.pem_root_certs = *std::move(ca);
  }
  if (!files.cert_file.empty()) {
    absl::StatusOr<PemKeyCertPair> pair = ReadCertificateAndKey(
        files.cert_file, "tls_cert_file", files.key_file, "tls_key_file");
    if (!pair.ok()) return pair.status();
    options.pem_cert_chain = std::move(pair->certificate_chain);
    options.pem_private_key = std::move(pair->private_key);
  }
  return grpc::SslCredentials(options);
}

}  // namespace stylemotion::client
