#pragma once
// Gradient all-reduce in buckets, overlapped with the backward pass: each parameter's hook copies
// its gradient into its bucket's flat buffer, and a full bucket's all-reduce starts at once (in
// bucket order, the same on every rank, as Gloo matches collectives by order) while backward goes
// on computing the rest. finish() waits for all of them and writes the sums back.
#include <torch/torch.h>
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>

#include <chrono>
#include <functional>
#include <vector>

#include "framework/train/train_sync.h"

namespace effort {

/// GradientSync over a c10d process group.
class GradientBuckets : public GradientSync {
 public:
  using OnError = std::function<void(const std::string& op, const std::string& detail)>;
  /// `wait_seconds` accumulates the time finish() spends blocked on the all-reduces; finish()
  /// waits `timeout` at most for all of them together (queued collectives time out one after
  /// another on Gloo's threads, so their own timeouts would add up).
  GradientBuckets(c10d::ProcessGroup& pg, std::vector<torch::Tensor> params, size_t bucket_bytes, OnError on_error,
                  double& wait_seconds, std::chrono::milliseconds timeout);
  ~GradientBuckets() override;
  void finish() override;
  size_t buckets() const { return buckets_.size(); }

 private:
  struct Bucket {
    std::vector<size_t> params;
    std::vector<int64_t> offsets;
    torch::Tensor flat;
    size_t ready = 0;
    c10::intrusive_ptr<c10d::Work> work;
  };
  void on_grad(size_t param, const torch::Tensor& grad);
  void launch_in_order();

  c10d::ProcessGroup& pg_;
  std::vector<torch::Tensor> params_;
  std::vector<std::pair<size_t, size_t>> where_;  // param -> (bucket, slot)
  std::vector<bool> got_;
  std::vector<unsigned> hooks_;
  std::vector<Bucket> buckets_;
  size_t next_launch_ = 0;
  OnError on_error_;
  std::chrono::milliseconds timeout_;
  double& wait_seconds_;
};

}  // namespace effort
