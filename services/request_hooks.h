#pragma once
// What a front end hands the model host with each request, without the host's (torch) headers.
#include <functional>
#include <optional>

#include "framework/core/error.h"
#include "services/status_table.h"  // error_code_name, which the front ends take from here

namespace effort {

/// Asked between DDIM steps: the code to stop a request with (kCancelled, kDeadlineExceeded)
/// or nothing to go on.
using RequestCheck = std::function<std::optional<ErrorCode>()>;
/// Told after each DDIM step of a request.
using StepReport = std::function<void(int step, int steps)>;

}  // namespace effort
