#pragma once
// What a front end hands the model host with each request, without the host's (torch) headers.
#include <functional>
#include <optional>

#include "framework/core/error.h"

namespace effort {

/// Asked between DDIM steps: the code to stop a request with (kCancelled, kDeadlineExceeded)
/// or nothing to go on.
using RequestCheck = std::function<std::optional<ErrorCode>()>;
/// Told after each DDIM step of a request.
using StepReport = std::function<void(int step, int steps)>;

/// The code's name as front ends and logs show it (gRPC's status names).
inline const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kConfig: return "INVALID_ARGUMENT";
    case ErrorCode::kNotFound: return "NOT_FOUND";
    case ErrorCode::kIo:
    case ErrorCode::kInternal: return "INTERNAL";
    case ErrorCode::kCancelled: return "CANCELLED";
    case ErrorCode::kDeadlineExceeded: return "DEADLINE_EXCEEDED";
    case ErrorCode::kResourceExhausted: return "RESOURCE_EXHAUSTED";
    case ErrorCode::kUnauthenticated: return "UNAUTHENTICATED";
    case ErrorCode::kUnavailable: return "UNAVAILABLE";
  }
  return "INTERNAL";
}

}  // namespace effort
