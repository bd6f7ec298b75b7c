// RETURN_IF_ERROR / ASSIGN_OR_RETURN: abseil 20220623 has no public versions.
#ifndef STYLEMOTION_COMMON_STATUS_MACROS_H_
#define STYLEMOTION_COMMON_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define SM_STATUS_CONCAT_INNER_(a, b) a##b
#define SM_STATUS_CONCAT_(a, b) SM_STATUS_CONCAT_INNER_(a, b)

// Returns the status from the enclosing function when `expr` is not OK.
#define RETURN_IF_ERROR(expr)                 \
  do {                                        \
    const ::absl::Status sm_status_ = (expr); \
    if (!sm_status_.ok()) return sm_status_;  \
  } while (0)

// `ASSIGN_OR_RETURN(auto x, F());` declares x from an OK StatusOr, else returns
// its status.
#define ASSIGN_OR_RETURN(lhs, expr)                                         \
  SM_ASSIGN_OR_RETURN_IMPL_(SM_STATUS_CONCAT_(sm_statusor_, __LINE__), lhs, \
                            expr)
#define SM_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                              \
  if (!tmp.ok()) return tmp.status();             \
  lhs = std::move(tmp).value()

#endif  // STYLEMOTION_COMMON_STATUS_MACROS_H_
