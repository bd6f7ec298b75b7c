#include "server/tenant_tokens.h"

#include <fstream>
#include <set>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace stylemotion::server {
namespace {

// Equal without an early exit: the time depends on `known`'s length only.
bool ConstantTimeEquals(absl::string_view presented, absl::string_view known) {
  size_t diff = presented.size() ^ known.size();
  for (size_t i = 0; i < known.size(); ++i) {
    const char p = i < presented.size() ? presented[i] : 0;
    diff |= static_cast<unsigned char>(p ^ known[i]);
  }
  return diff == 0;
}

}  // namespace

absl::StatusOr<TenantTokens::Entries> TenantTokens::Read(
    const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("--auth_tokens_file = ", path, ": cannot be read"));
  }
  Entries entries;
  std::set<std::string> seen;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string uncommented = line.substr(0, line.find('#'));
    const absl::string_view text = absl::StripAsciiWhitespace(uncommented);
    if (text.empty()) continue;
    const std::vector<absl::string_view> fields =
        absl::StrSplit(text, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    const auto bad = [&](absl::string_view why) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--auth_tokens_file = ", path, " line ", number, ": ", why));
    };
    if (fields.size() != 2) return bad("want \"TENANT TOKEN\"");
    if (fields[1].size() < kMinTokenBytes) {
      return bad(absl::StrCat("the token has ", fields[1].size(),
                              " characters; at least ", kMinTokenBytes));
    }
    if (!seen.insert(std::string(fields[1])).second) {
      return bad("the token is used on an earlier line");
    }
    entries.emplace_back(std::string(fields[1]), std::string(fields[0]));
  }
  if (entries.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--auth_tokens_file = ", path, " holds no token"));
  }
  return entries;
}

absl::StatusOr<std::unique_ptr<TenantTokens>> TenantTokens::Load(
    const std::string& path) {
  std::unique_ptr<TenantTokens> tokens(new TenantTokens(path));
  absl::StatusOr<int> count = tokens->Reload();
  if (!count.ok()) return count.status();
  return tokens;
}

absl::StatusOr<int> TenantTokens::Reload() {
  absl::StatusOr<Entries> entries = Read(path_);
  if (!entries.ok()) return entries.status();
  absl::MutexLock lock(&mu_);
  tokens_ = *std::move(entries);
  return static_cast<int>(tokens_.size());
}

absl::StatusOr<std::string> TenantTokens::Authenticate(
    std::optional<absl::string_view> authorization) const {
  if (!authorization.has_value()) {
    return absl::UnauthenticatedError(
        "no authorization metadata; send \"authorization: Bearer TOKEN\"");
  }
  constexpr absl::string_view kBearer = "Bearer ";
  if (!absl::StartsWith(*authorization, kBearer)) {
    return absl::UnauthenticatedError(
        "authorization metadata is not \"Bearer TOKEN\"");
  }
  const absl::string_view presented = authorization->substr(kBearer.size());
  absl::MutexLock lock(&mu_);
  const std::string* tenant = nullptr;
  for (const auto& [token, owner] : tokens_) {
    if (ConstantTimeEquals(presented, token)) tenant = &owner;
  }
  if (tenant == nullptr) {
    return absl::UnauthenticatedError("the bearer token is not known");
  }
  return *tenant;
}

}  // namespace stylemotion::server
