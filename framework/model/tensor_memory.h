#pragma once
// How much tensor memory a piece of work needs, measured rather than guessed: the server sizes
// requests by it (services/request_memory.h).
#include <cstdint>
#include <functional>

namespace effort {

/// Runs `work` with every CPU tensor allocation counted and returns the most bytes of tensors
/// it had allocated and not yet freed at once (tensors freed during `work` that existed before
/// it are not subtracted, so the figure errs high). Not for concurrent use: other threads'
/// tensors allocated meanwhile are counted too.
int64_t peak_tensor_bytes(const std::function<void()>& work);

}  // namespace effort
