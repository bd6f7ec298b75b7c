#include "client/tls_credentials.h"

#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "models/base/file_util.h"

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
    absl::StatusOr<std::string> ca = ReadPemFile(files.ca_file,
                                                 "tls_ca_file",
                                                 "-----BEGIN CERTIFICATE-----",
                                                 "CA certificate");
    if (!ca.ok()) return ca.status();
    options.pem_root_certs = *std::move(ca);
  }
  if (!files.cert_file.empty()) {
    absl::StatusOr<std::string> cert =
        ReadPemFile(files.cert_file,
                    "tls_cert_file",
                    "-----BEGIN CERTIFICATE-----",
                    "certificate");
    if (!cert.ok()) return cert.status();
    // "BEGIN PRIVATE KEY", "BEGIN RSA PRIVATE KEY", "BEGIN EC PRIVATE KEY".
    absl::StatusOr<std::string> key = ReadPemFile(
        files.key_file, "tls_key_file", "PRIVATE KEY-----", "private key");
    if (!key.ok()) return key.status();
    options.pem_cert_chain = *std::move(cert);
    options.pem_private_key = *std::move(key);
  }
  return grpc::SslCredentials(options);
}

}  // namespace stylemotion::client
