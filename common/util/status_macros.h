// status_macros.h — the two propagation macros Debian's abseil (20220623) lacks.
//
//   absl::Status Load(...) {
//     OLDEX_RETURN_IF_ERROR(Open(path));
//     OLDEX_ASSIGN_OR_RETURN(Schema schema, ReadNames(path));
//   }
#pragma once

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define OLDEX_STATUS_CONCAT_INNER(a, b) a##b
#define OLDEX_STATUS_CONCAT(a, b) OLDEX_STATUS_CONCAT_INNER(a, b)

// OLDEX_RETURN_IF_ERROR(expr) returns expr's status from the calling function if it is not OK.
#define OLDEX_RETURN_IF_ERROR(expr)                \
  do {                                             \
    const absl::Status oldex_status_ = (expr);     \
    if (!oldex_status_.ok()) return oldex_status_; \
  } while (false)

// OLDEX_ASSIGN_OR_RETURN(lhs, expr) evaluates the StatusOr expr; on error returns its status,
// otherwise moves the value into lhs (which may be a declaration).
#define OLDEX_ASSIGN_OR_RETURN(lhs, expr) \
  OLDEX_ASSIGN_OR_RETURN_IMPL(OLDEX_STATUS_CONCAT(oldex_statusor_, __LINE__), lhs, expr)
#define OLDEX_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                \
  if (!tmp.ok()) return std::move(tmp).status();    \
  lhs = std::move(tmp).value()
