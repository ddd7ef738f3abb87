#pragma once
// A caching CPU allocator for LibTorch's large tensors.
#include <cstddef>
#include <cstdint>

namespace effort {

/// Makes LibTorch take every CPU tensor of kMinCachedBytes or more from a process-wide cache of
/// 2 MiB-aligned, transparent-huge-page blocks, and put it back there when freed. glibc maps each
/// block above 32 MiB afresh (its ceiling for the mmap threshold, see malloc_tuning.h), so a
/// paper-size step page-faulted and zeroed its feed-forward activations and attention scores
/// (90 MB and 34 MB at batch 64) on every use; LibTorch's own CPU allocator caches nothing.
/// What it maps, live and cached, stays within a quarter (at least 64 MiB) above the most the
/// process ever had live: a request it cannot serve first unmaps the blocks freed longest ago
/// until the new block fits. Smaller tensors stay with malloc. Call once,
/// first thing in main(); later calls do nothing, and EFFORT_TENSOR_CACHE=0 in the environment
/// leaves LibTorch's allocator in place.
void install_tensor_block_cache();

/// Turns caching on (the default once installed) or off: off, new tensors come from LibTorch's
/// default allocator, so a benchmark can compare both in one process.
void set_tensor_block_cache_enabled(bool enabled);

/// What the cache has done since installation, for tests and benchmarks.
struct TensorBlockCacheStats {
  int64_t hits = 0;          // requests served from a cached block
  int64_t misses = 0;        // requests that mapped a new block
  int64_t cached_bytes = 0;  // held now, free for reuse
  int64_t live_bytes = 0;    // handed out now
  int64_t peak_live_bytes = 0;
};
TensorBlockCacheStats tensor_block_cache_stats();

/// Smallest request the cache serves; smaller ones go to malloc, which keeps them in its heap.
constexpr size_t kMinCachedBytes = size_t{4} << 20;

}  // namespace effort
