// TLS material read from PEM files and checked with OpenSSL before gRPC gets
// it, so that a wrong file is refused at start with a message naming its flag
// and what is wrong with it (gRPC would only fail the listen, or every
// connection, with "cannot listen" or "empty address list"). Shared by the
// server and the client tools; not part of the model library.
#ifndef STYLEMOTION_COMMON_PEM_FILES_H_
#define STYLEMOTION_COMMON_PEM_FILES_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"

namespace stylemotion {

struct PemKeyCertPair {
  std::string certificate_chain;  // PEM, the holder's certificate first
  std::string private_key;        // PEM, unencrypted
  // The first certificate's subject and expiry, for logs: "CN=server, valid
  // until Dec 19 23:50:30 2026 GMT".
  std::string summary;
  // Its expiry (notAfter) in Unix seconds, for alerting; 0 if unreadable.
  int64_t not_after_unix_seconds = 0;
};

// The certificate chain in `cert_path` and its private key in `key_path`:
// each must parse, the key must not be encrypted (no one is there to type a
// passphrase) and must be the first certificate's, and OpenSSL's TLS layer
// must accept the pair (its security level refuses weak keys and digests).
// ReadSmallFile's errors, or INVALID_ARGUMENT; messages start with "--<flag>: "
// and name the file.
absl::StatusOr<PemKeyCertPair> ReadCertificateAndKey(
    const std::string& cert_path, const std::string& cert_flag,
    const std::string& key_path, const std::string& key_flag);

// PEM CA certificates (one or more) from `path`, each of which must parse.
absl::StatusOr<std::string> ReadCaCertificates(const std::string& path,
                                               const std::string& flag);

}  // namespace stylemotion

#endif  // STYLEMOTION_COMMON_PEM_FILES_H_
