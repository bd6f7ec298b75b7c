// What each tenant holds at once (Session streams, bakes), counted against a
// per-tenant limit (--max_sessions_per_tenant, --max_bakes_per_tenant).
#ifndef STYLEMOTION_SERVER_TENANT_QUOTA_H_
#define STYLEMOTION_SERVER_TENANT_QUOTA_H_

#include <map>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace stylemotion::server {

class TenantQuota {
 public:
  explicit TenantQuota(int limit) : limit_(limit) {}  // 0: no limit

  // Takes one for `tenant`; false (nothing taken) at the limit.
  bool Take(const std::string& tenant) ABSL_LOCKS_EXCLUDED(mu_);
  // Gives back one Take() took.
  void Release(const std::string& tenant) ABSL_LOCKS_EXCLUDED(mu_);
  int limit() const { return limit_; }

 private:
  const int limit_;
  absl::Mutex mu_;
  std::map<std::string, int> held_ ABSL_GUARDED_BY(mu_);  // > 0 only
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_TENANT_QUOTA_H_
