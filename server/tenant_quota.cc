#include "server/tenant_quota.h"

namespace stylemotion::server {

bool TenantQuota::Take(const std::string& tenant) {
  absl::MutexLock lock(&mu_);
  auto it = held_.find(tenant);
  const int held = it == held_.end() ? 0 : it->second;
  if (limit_ > 0 && held >= limit_) return false;
  held_[tenant] = held + 1;
  return true;
}

void TenantQuota::Release(const std::string& tenant) {
  absl::MutexLock lock(&mu_);
  auto it = held_.find(tenant);
  if (it != held_.end() && --it->second <= 0) held_.erase(it);
}

}  // namespace stylemotion::server
