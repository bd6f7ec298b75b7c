#include "client/tls_flags.h"

#include <string>

#include "absl/flags/flag.h"
#include "client/tls_credentials.h"

ABSL_FLAG(bool, tls, false,
          "connect with TLS, checking the server against the system's CA "
          "roots (implied by any other --tls_ flag)");
ABSL_FLAG(std::string, tls_ca_file, "",
          "PEM CA certificates to check the server's certificate against");
ABSL_FLAG(std::string, tls_cert_file, "",
          "PEM client certificate for a server that requires one (mutual TLS)");
ABSL_FLAG(std::string, tls_key_file, "", "PEM private key of --tls_cert_file");
ABSL_FLAG(std::string, tls_server_name, "",
          "the name the server's certificate must carry, when it is not the "
          "host in --server (empty: that host)");

namespace stylemotion::client {

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>>
ChannelCredentialsFromFlags() {
  ClientTlsFiles files;
  files.tls = absl::GetFlag(FLAGS_tls);
  files.ca_file = absl::GetFlag(FLAGS_tls_ca_file);
  files.cert_file = absl::GetFlag(FLAGS_tls_cert_file);
  files.key_file = absl::GetFlag(FLAGS_tls_key_file);
  return MakeChannelCredentials(files);
}

const char* TlsFlagsFile() { return __FILE__; }

std::string TlsServerNameFromFlags() {
  return absl::GetFlag(FLAGS_tls_server_name);
}

}  // namespace stylemotion::client
