// Early-return helpers for absl::Status / absl::StatusOr.
#pragma once

#include "absl/status/status.h"

#define GEODESIC_CONCAT_INNER(a, b) a##b
#define GEODESIC_CONCAT(a, b) GEODESIC_CONCAT_INNER(a, b)

// Returns from the current function when `expr` (an absl::Status) is not OK.
#define RETURN_IF_ERROR(expr)                            \
  do {                                                   \
    const ::absl::Status _status_to_check = (expr);      \
    if (!_status_to_check.ok()) return _status_to_check; \
  } while (0)

// `lhs = value of expr` (an absl::StatusOr<T>), or returns its error.
#define ASSIGN_OR_RETURN(lhs, expr) \
  ASSIGN_OR_RETURN_IMPL(GEODESIC_CONCAT(_status_or_, __LINE__), lhs, expr)
#define ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr)    \
  auto tmp = (expr);                             \
  if (!tmp.ok()) return std::move(tmp).status(); \
  lhs = std::move(tmp).value()
