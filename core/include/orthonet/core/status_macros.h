// Early returns on a failed Status or StatusOr, so that a function reads as its happy path (the
// shape of abseil's status macros). Use them in functions that return Status or StatusOr<T>.
//
//   ORTHONET_RETURN_IF_ERROR(tx.Begin());
//   ORTHONET_ASSIGN_OR_RETURN(std::uint64_t n, db.CountViews());
#pragma once

#include <utility>

#include "orthonet/core/status.h"

#define ORTHONET_STATUS_CONCAT_INNER(a, b) a##b
#define ORTHONET_STATUS_CONCAT(a, b) ORTHONET_STATUS_CONCAT_INNER(a, b)

// Evaluates `expr` (a Status) once and returns it from the enclosing function when not OK.
#define ORTHONET_RETURN_IF_ERROR(expr)                   \
  do {                                                   \
    ::orthonet::Status orthonet_status_ = (expr);        \
    if (!orthonet_status_.ok()) return orthonet_status_; \
  } while (false)

// Evaluates `expr` (a StatusOr<T>) once; returns its Status when not OK, else moves its value
// into `lhs` (a declaration such as `auto x` or an existing variable).
#define ORTHONET_ASSIGN_OR_RETURN(lhs, expr) \
  ORTHONET_ASSIGN_OR_RETURN_IMPL(ORTHONET_STATUS_CONCAT(orthonet_statusor_, __LINE__), lhs, expr)

#define ORTHONET_ASSIGN_OR_RETURN_IMPL(statusor, lhs, expr) \
  auto statusor = (expr);                                   \
  if (!statusor.ok()) return statusor.status();             \
  lhs = std::move(statusor).value()
