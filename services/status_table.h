#pragma once
// One table from the framework's error codes to what each transport says: the gRPC status (its
// name, which logs and the HTTP error body show too, and its number) and the HTTP status.
#include <cstddef>

#include "framework/core/error.h"

namespace effort {

struct StatusRow {
  ErrorCode code;
  const char* name;  // gRPC's status name
  int grpc;          // grpc::StatusCode's value
  int http;
};

// The first row of a gRPC code is the error code a client maps it back to.
inline constexpr StatusRow kStatusTable[] = {
    {ErrorCode::kInvalidArgument, "INVALID_ARGUMENT", 3, 400},
    {ErrorCode::kConfig, "INVALID_ARGUMENT", 3, 400},
    {ErrorCode::kNotFound, "NOT_FOUND", 5, 404},
    {ErrorCode::kIo, "INTERNAL", 13, 500},
    {ErrorCode::kInternal, "INTERNAL", 13, 500},
    {ErrorCode::kCancelled, "CANCELLED", 1, 499},  // nginx's "client closed request"
    {ErrorCode::kDeadlineExceeded, "DEADLINE_EXCEEDED", 4, 504},
    {ErrorCode::kResourceExhausted, "RESOURCE_EXHAUSTED", 8, 429},
    {ErrorCode::kUnauthenticated, "UNAUTHENTICATED", 16, 401},
    {ErrorCode::kUnavailable, "UNAVAILABLE", 14, 503},
    {ErrorCode::kPermissionDenied, "PERMISSION_DENIED", 7, 403},
};

inline const StatusRow& status_row(ErrorCode code) {
  for (const auto& r : kStatusTable)
    if (r.code == code) return r;
  return kStatusTable[4];  // kInternal
}

/// The code's name as front ends and logs show it (gRPC's status names).
inline const char* error_code_name(ErrorCode code) { return status_row(code).name; }

/// A gRPC status number as an error code (kIo for one the table does not name).
inline ErrorCode error_code_of_grpc(int grpc) {
  for (const auto& r : kStatusTable)
    if (r.grpc == grpc) return r.code;
  return ErrorCode::kIo;
}

}  // namespace effort
