// Small helpers for propagating absl::Status (RETURN_IF_ERROR, ASSIGN_OR_RETURN).
// Any code in the project may use them; they hold no state.
#ifndef MUGL_MOTION_STATUS_MACROS_H_
#define MUGL_MOTION_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define MUGL_CONCAT_INNER_(a, b) a##b
#define MUGL_CONCAT_(a, b) MUGL_CONCAT_INNER_(a, b)

// Returns from the enclosing function if `expr` is not OK.
#define MUGL_RETURN_IF_ERROR(expr)               \
  do {                                           \
    ::absl::Status mugl_status_ = (expr);        \
    if (!mugl_status_.ok()) return mugl_status_; \
  } while (0)

// `lhs = value of expr`, or returns its error status.
#define MUGL_ASSIGN_OR_RETURN(lhs, expr) \
  MUGL_ASSIGN_OR_RETURN_IMPL_(MUGL_CONCAT_(mugl_statusor_, __LINE__), lhs, expr)

#define MUGL_ASSIGN_OR_RETURN_IMPL_(statusor, lhs, expr)   \
  auto statusor = (expr);                                  \
  if (!statusor.ok()) return std::move(statusor).status(); \
  lhs = std::move(statusor).value()

#endif  // MUGL_MOTION_STATUS_MACROS_H_
