#include "client/tls_flags.h"

#include <cstdlib>
#include <fstream>
#include <string>

#include "absl/flags/flag.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/tls_credentials.h"

ABSL_FLAG(bool, tls, false,
          "connect with TLS, checking the server against the system's CA "
          "roots (implied by any other --tls_ flag)");
ABSL_FLAG(std::string, tls_ca_file, "",
          "PEM CA certificates to check the server's certificate against");
ABSL_FLAG(std::string, tls_cert_file, "",
          "PEM client certificate for a server that requires one (mutual TLS)");
ABSL_FLAG(std::string, tls_key_file, "", "PEM private key of --tls_cert_file");
ABSL_FLAG(std::string, auth_token_file, "",
          "a file whose first line is a bearer token, sent as "
          "\"authorization: Bearer TOKEN\" to a server with "
          "--auth_tokens_file (else $STYLEMOTION_AUTH_TOKEN, else none)");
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

absl::StatusOr<std::string> BearerTokenFromFlags() {
  const std::string path = absl::GetFlag(FLAGS_auth_token_file);
  if (path.empty()) {
    const char* env = std::getenv("STYLEMOTION_AUTH_TOKEN");
    return env == nullptr ? std::string() : std::string(env);
  }
  std::ifstream in(path);
  std::string token;
  if (!in || !std::getline(in, token)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--auth_token_file=", path, ": cannot read a line"));
  }
  token = std::string(absl::StripAsciiWhitespace(token));
  if (token.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--auth_token_file=", path, ": the first line is empty"));
  }
  return token;
}

}  // namespace stylemotion::client
