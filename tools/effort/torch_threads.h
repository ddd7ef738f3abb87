#pragma once
// LibTorch 1.13 starts with one intra-op thread here; every torch command sets it explicitly.
namespace effort::cli {
/// `threads` <= 0 means EFFORT_TORCH_THREADS if set, else one per core.
void set_torch_threads(int threads);
}  // namespace effort::cli
