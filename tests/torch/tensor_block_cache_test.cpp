// The tensor block cache: reuse of freed blocks, what it leaves to malloc, the bound on what it
// holds, switching it off, and LibTorch's raw allocation path.
#include <c10/core/CPUAllocator.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdint>

#include "framework/model/tensor_block_cache.h"

namespace effort {
namespace {

// The whole torch test binary runs with the cache, as the effort binary does.
[[maybe_unused]] const bool kCacheInstalled = (install_tensor_block_cache(), true);

constexpr int64_t kMiB = int64_t{1} << 20;

torch::Tensor floats_of(int64_t bytes) { return torch::empty({bytes / 4}); }

TEST(TensorBlockCache, ReusesAFreedBlockOfTheSameSizeAlignedToHugePages) {
  auto a = floats_of(10 * kMiB);
  void* first = a.data_ptr();
  EXPECT_EQ(reinterpret_cast<uintptr_t>(first) % (2 * kMiB), 0u);
  a.fill_(3.0f);
  a = torch::Tensor();
  const auto before = tensor_block_cache_stats();
  auto b = floats_of(10 * kMiB);
  EXPECT_EQ(b.data_ptr(), first);
  EXPECT_EQ(tensor_block_cache_stats().hits, before.hits + 1);
  // A reused block is usable memory like any other: arithmetic on it is exact.
  b.fill_(1.5f);
  EXPECT_EQ(b.sum().item<double>(), 1.5 * b.numel());
}

TEST(TensorBlockCache, LeavesSmallTensorsToMalloc) {
  const auto before = tensor_block_cache_stats();
  auto s = floats_of(static_cast<int64_t>(kMinCachedBytes) - 4 * 1024);
  const auto after = tensor_block_cache_stats();
  EXPECT_EQ(after.hits + after.misses, before.hits + before.misses);
  EXPECT_EQ(after.live_bytes, before.live_bytes);
}

TEST(TensorBlockCache, NeverServesASmallRequestFromAMuchBiggerBlock) {
  auto big = floats_of(64 * kMiB);
  void* big_ptr = big.data_ptr();
  big = torch::Tensor();
  auto small = floats_of(8 * kMiB);
  EXPECT_NE(small.data_ptr(), big_ptr);
}

TEST(TensorBlockCache, WhatItMapsFollowsTheLivePeak) {
  // 40 sizes one after another, each freed before the next: without eviction 1 GiB would stay
  // mapped for a live peak of 46 MiB.
  for (int64_t mib = 6; mib < 46; ++mib) floats_of(mib * kMiB);
  const auto s = tensor_block_cache_stats();
  EXPECT_LE(s.cached_bytes + s.live_bytes, s.peak_live_bytes + std::max(s.peak_live_bytes / 4, 64 * kMiB));
}

TEST(TensorBlockCache, ARepeatedStepIsServedFromTheCache) {
  auto step = [] {
    auto a = floats_of(8 * kMiB), b = floats_of(6 * kMiB);
    a = torch::Tensor();
    auto c = floats_of(10 * kMiB), d = floats_of(8 * kMiB);
  };
  step();
  const auto before = tensor_block_cache_stats();
  for (int i = 0; i < 5; ++i) step();
  const auto after = tensor_block_cache_stats();
  EXPECT_EQ(after.misses, before.misses);
  EXPECT_EQ(after.hits, before.hits + 20);
}

TEST(TensorBlockCache, SwitchedOffItCachesNothingAndReleasesWhatItHeld) {
  auto held = floats_of(12 * kMiB);
  { auto freed = floats_of(16 * kMiB); }
  EXPECT_GT(tensor_block_cache_stats().cached_bytes, 0);
  set_tensor_block_cache_enabled(false);
  EXPECT_EQ(tensor_block_cache_stats().cached_bytes, 0);
  const auto off = tensor_block_cache_stats();
  { auto plain = floats_of(16 * kMiB); }
  held = torch::Tensor();  // handed out before: unmapped now, not cached
  const auto after = tensor_block_cache_stats();
  EXPECT_EQ(after.hits + after.misses, off.hits + off.misses);
  EXPECT_EQ(after.cached_bytes, 0);
  EXPECT_EQ(after.live_bytes, off.live_bytes - 12 * kMiB);
  set_tensor_block_cache_enabled(true);
  { auto again = floats_of(16 * kMiB); }
  EXPECT_GT(tensor_block_cache_stats().cached_bytes, 0);
}

TEST(TensorBlockCache, RawAllocationsOfBothSizesComeBack) {
  c10::Allocator* a = c10::GetCPUAllocator();
  const auto before = tensor_block_cache_stats();
  void* big = a->raw_allocate(static_cast<size_t>(9 * kMiB));
  void* small = a->raw_allocate(1024);
  EXPECT_EQ(tensor_block_cache_stats().live_bytes, before.live_bytes + 10 * kMiB);  // rounded up to 2 MiB
  a->raw_deallocate(big);
  a->raw_deallocate(small);
  EXPECT_EQ(tensor_block_cache_stats().live_bytes, before.live_bytes);
}

}  // namespace
}  // namespace effort
