#include "framework/model/tensor_memory.h"

#include <c10/core/CPUAllocator.h>

#include <algorithm>
#include <mutex>
#include <unordered_map>

namespace effort {
namespace {

/// Forwards to the allocator it replaced and counts live bytes. It hands out the data pointer as
/// its own context (as LibTorch's allocators do), so raw_allocate works through it too.
class CountingAllocator final : public c10::Allocator {
 public:
  c10::DataPtr allocate(size_t n) const override {
    c10::DataPtr d = inner_->allocate(n);
    void* p = d.get();
    if (!p || p != d.get_context()) return d;  // not a plain block: left uncounted
    // The inner allocators' contexts are their data pointers, freed by their raw deleters.
    d.release_context();
    std::lock_guard<std::mutex> lock(mu_);
    live_[p] = {n, inner_->raw_deleter()};
    bytes_ += static_cast<int64_t>(n);
    peak_ = std::max(peak_, bytes_);
    return {p, p, &release, c10::Device(c10::DeviceType::CPU)};
  }
  c10::DeleterFnPtr raw_deleter() const override { return &release; }

  /// Starts counting from zero in front of `inner`.
  void begin(c10::Allocator* inner) {
    std::lock_guard<std::mutex> lock(mu_);
    inner_ = inner;
    bytes_ = peak_ = 0;
  }
  int64_t peak() const {
    std::lock_guard<std::mutex> lock(mu_);
    return peak_;
  }

  static void release(void* p);

 private:
  struct Block {
    size_t size;
    c10::DeleterFnPtr free;
  };
  c10::Allocator* inner_ = nullptr;
  mutable std::mutex mu_;
  mutable std::unordered_map<void*, Block> live_;
  mutable int64_t bytes_ = 0, peak_ = 0;
};

// Never destroyed: a tensor allocated through it may be freed long after the measurement.
CountingAllocator* g_counting = new CountingAllocator;

void CountingAllocator::release(void* p) {
  Block b;
  {
    std::lock_guard<std::mutex> lock(g_counting->mu_);
    auto it = g_counting->live_.find(p);
    if (it == g_counting->live_.end()) return;
    b = it->second;
    g_counting->live_.erase(it);
    g_counting->bytes_ -= static_cast<int64_t>(b.size);
  }
  b.free(p);
}

std::mutex g_measuring;

}  // namespace

int64_t peak_tensor_bytes(const std::function<void()>& work) {
  std::lock_guard<std::mutex> one_at_a_time(g_measuring);
  c10::Allocator* before = c10::GetCPUAllocator();
  g_counting->begin(before);
  // LibTorch keeps the allocator of the highest priority given so far: the top one, both ways.
  c10::SetCPUAllocator(g_counting, /*priority=*/255);
  struct Restore {
    c10::Allocator* before;
    ~Restore() { c10::SetCPUAllocator(before, /*priority=*/255); }
  } restore{before};
  work();
  return g_counting->peak();
}

}  // namespace effort
