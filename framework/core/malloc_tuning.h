#pragma once
// Process-wide malloc settings for tensor-heavy work.

namespace effort {

/// Keeps freed tensor memory inside the process. LibTorch's CPU allocator takes every tensor
/// from malloc, and glibc returns large freed blocks to the kernel (mmap'd blocks at once, the
/// heap top once it passes the trim threshold), so every training step page-faults and
/// zero-fills its activations again. Measured here on the small denoiser step: 0.62 s -> 0.34 s
/// and system time 4.8 s -> 1.2 s. Blocks above 32 MiB (glibc's ceiling for the mmap threshold)
/// are mapped per allocation; install_tensor_block_cache() (framework/model/tensor_block_cache.h)
/// keeps LibTorch's. Call once, first thing in main().
void keep_tensor_memory_in_process();

/// Hands the free memory glibc keeps back to the kernel (malloc_trim), for a benchmark that
/// measures one allocator after another in the same process.
void release_free_heap_memory();

}  // namespace effort
