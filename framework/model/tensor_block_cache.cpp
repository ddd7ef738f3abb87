#include "framework/model/tensor_block_cache.h"

#include <c10/core/CPUAllocator.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace effort {

namespace {

constexpr size_t kHugePage = size_t{2} << 20;
constexpr int64_t kSlackBytes = int64_t{64} << 20;

size_t round_up(size_t n, size_t to) { return (n + to - 1) / to * to; }

class TensorBlockCache final : public c10::Allocator {
 public:
  explicit TensorBlockCache(c10::Allocator* fallback)
      : fallback_(fallback), fallback_delete_(fallback->raw_deleter()) {}

  c10::DataPtr allocate(size_t n) const override {
    if (n < kMinCachedBytes || !enabled_.load(std::memory_order_relaxed)) return fallback_->allocate(n);
    void* p = const_cast<TensorBlockCache*>(this)->take(n);
    return {p, p, &release, c10::Device(c10::DeviceType::CPU)};
  }

  // raw_allocate() hands out the context, which is the data pointer for both kinds of block, so
  // one deleter tells them apart by whether the cache handed the pointer out.
  c10::DeleterFnPtr raw_deleter() const override { return &release; }

  void set_enabled(bool on) {
    enabled_.store(on);
    if (!on) {
      std::lock_guard<std::mutex> lock(mu_);
      while (!free_.empty()) evict_oldest();
    }
  }

  TensorBlockCacheStats stats() {
    std::lock_guard<std::mutex> lock(mu_);
    return stats_;
  }

  static void release(void* p);

 private:
  struct FreeBlock {
    void* ptr;
    size_t size;
    uint64_t freed_at;
  };

  void* take(size_t n) {
    const size_t want = round_up(n, kHugePage);
    std::lock_guard<std::mutex> lock(mu_);
    // Best fit within an eighth: a step asks for the same sizes every time, so exact fits are
    // the rule, and a small block is never served from a much bigger one.
    size_t best = free_.size();
    for (size_t i = 0; i < free_.size(); ++i)
      if (free_[i].size >= want && free_[i].size <= want + want / 8 &&
          (best == free_.size() || free_[i].size < free_[best].size))
        best = i;
    if (best != free_.size()) {
      FreeBlock b = free_[best];
      free_[best] = free_.back();
      free_.pop_back();
      stats_.cached_bytes -= static_cast<int64_t>(b.size);
      return hand_out(b.ptr, b.size, &stats_.hits);
    }
    // Sizes the process no longer asks for make way once what is mapped would pass the live
    // peak by more than the slack, so the footprint follows the live peak.
    const int64_t peak = std::max(stats_.peak_live_bytes, stats_.live_bytes + static_cast<int64_t>(want));
    const int64_t budget = peak + std::max<int64_t>(peak / 4, kSlackBytes);
    while (!free_.empty() && stats_.live_bytes + stats_.cached_bytes + static_cast<int64_t>(want) > budget)
      evict_oldest();
    void* p = map_block(want);
    while (!p && !free_.empty()) {
      evict_oldest();
      p = map_block(want);
    }
    TORCH_CHECK(p, "tensor block cache: cannot map ", want, " bytes (", stats_.live_bytes, " bytes of tensors live)");
    return hand_out(p, want, &stats_.misses);
  }

  void* hand_out(void* p, size_t size, int64_t* counter) {
    live_[p] = size;
    stats_.live_bytes += static_cast<int64_t>(size);
    stats_.peak_live_bytes = std::max(stats_.peak_live_bytes, stats_.live_bytes);
    ++*counter;
    return p;
  }

  // Returns false when the block is not the cache's.
  bool give_back(void* p) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = live_.find(p);
    if (it == live_.end()) return false;
    const size_t size = it->second;
    live_.erase(it);
    stats_.live_bytes -= static_cast<int64_t>(size);
    if (enabled_.load(std::memory_order_relaxed)) {
      free_.push_back({p, size, ++clock_});
      stats_.cached_bytes += static_cast<int64_t>(size);
    } else {
      munmap(p, size);
    }
    return true;
  }

  size_t evict_oldest() {
    size_t oldest = 0;
    for (size_t i = 1; i < free_.size(); ++i)
      if (free_[i].freed_at < free_[oldest].freed_at) oldest = i;
    FreeBlock b = free_[oldest];
    free_[oldest] = free_.back();
    free_.pop_back();
    munmap(b.ptr, b.size);
    stats_.cached_bytes -= static_cast<int64_t>(b.size);
    return b.size;
  }

  // A 2 MiB-aligned anonymous mapping, advised for transparent huge pages: a 90 MB tensor then
  // faults 45 times instead of 22,000, and its matmuls miss the TLB less.
  static void* map_block(size_t size) {
    void* raw = mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) return nullptr;
    const auto start = reinterpret_cast<uintptr_t>(raw), aligned = round_up(start, kHugePage);
    if (aligned > start) munmap(raw, aligned - start);
    if (const size_t tail = start + size + kHugePage - (aligned + size))
      munmap(reinterpret_cast<void*>(aligned + size), tail);
    void* p = reinterpret_cast<void*>(aligned);
#ifdef MADV_HUGEPAGE
    madvise(p, size, MADV_HUGEPAGE);
#endif
    return p;
  }

  c10::Allocator* fallback_;
  c10::DeleterFnPtr fallback_delete_;
  std::atomic<bool> enabled_{true};
  std::mutex mu_;
  std::vector<FreeBlock> free_;
  std::unordered_map<void*, size_t> live_;
  uint64_t clock_ = 0;
  TensorBlockCacheStats stats_;
};

// Never destroyed: tensors held by static objects are freed after main() returns.
TensorBlockCache* g_cache = nullptr;
std::once_flag g_install;

void TensorBlockCache::release(void* p) {
  if (!g_cache->give_back(p)) g_cache->fallback_delete_(p);
}

}  // namespace

void install_tensor_block_cache() {
  std::call_once(g_install, [] {
    // An escape hatch for comparing against LibTorch's own allocator from outside the process.
    if (const char* env = std::getenv("EFFORT_TENSOR_CACHE"); env && std::string(env) == "0") return;
    g_cache = new TensorBlockCache(c10::GetDefaultCPUAllocator());
    c10::SetCPUAllocator(g_cache, /*priority=*/1);
  });
}

void set_tensor_block_cache_enabled(bool enabled) {
  if (g_cache) g_cache->set_enabled(enabled);
}

TensorBlockCacheStats tensor_block_cache_stats() { return g_cache ? g_cache->stats() : TensorBlockCacheStats{}; }

}  // namespace effort
