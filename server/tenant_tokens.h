// Bearer tokens: who a caller is. A file of lines "TENANT TOKEN" ('#' starts a
// comment; tokens of at least 16 characters, each used once) is read at start
// and again on SIGHUP; every RPC but the health check must carry
// "authorization: Bearer TOKEN". A token is compared with every known one in
// time that depends only on the known tokens' lengths, never stopping early.
#ifndef STYLEMOTION_SERVER_TENANT_TOKENS_H_
#define STYLEMOTION_SERVER_TENANT_TOKENS_H_

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"

namespace stylemotion::server {

inline constexpr size_t kMinTokenBytes = 16;

class TenantTokens {
 public:
  // INVALID_ARGUMENT naming the file and line for a malformed file, NOT_FOUND
  // when it cannot be read.
  static absl::StatusOr<std::unique_ptr<TenantTokens>> Load(
      const std::string& path);

  // Reads the file again; on an error the tokens in use stay. Returns how
  // many tokens are known.
  absl::StatusOr<int> Reload() ABSL_LOCKS_EXCLUDED(mu_);

  // The tenant of an "authorization" header value ("Bearer TOKEN");
  // UNAUTHENTICATED, saying why, when it is missing, malformed or unknown.
  absl::StatusOr<std::string> Authenticate(
      std::optional<absl::string_view> authorization) const
      ABSL_LOCKS_EXCLUDED(mu_);

 private:
  using Entries = std::vector<std::pair<std::string, std::string>>;
  static absl::StatusOr<Entries> Read(const std::string& path);
  explicit TenantTokens(std::string path) : path_(std::move(path)) {}

  const std::string path_;
  mutable absl::Mutex mu_;
  Entries tokens_ ABSL_GUARDED_BY(mu_);  // (token, tenant)
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_TENANT_TOKENS_H_
