#pragma once
// The seam between the one training loop and data-parallel training. A single process uses the
// defaults (nothing to exchange); framework/dist implements it over a c10d process group.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

namespace effort {

/// Exchanges a module's gradients after backward; made per trainer by TrainSync::attach.
class GradientSync {
 public:
  virtual ~GradientSync() = default;
  /// Called right after backward: each gradient becomes the sum over ranks.
  virtual void finish() = 0;
};

/// What the trainer needs from its ranks. Every rank calls the same methods in the same order.
class TrainSync {
 public:
  virtual ~TrainSync() = default;
  virtual int rank() const { return 0; }
  virtual int world() const { return 1; }
  /// Only the writer (rank 0) prepares the run folder, logs, and writes checkpoints and metrics.
  bool writer() const { return rank() == 0; }
  /// Rank 0's parameters and buffers of `module` on every rank.
  virtual void broadcast(torch::nn::Module& module) {}
  /// Gradient exchange for these parameters (nullptr: nothing to exchange).
  virtual std::unique_ptr<GradientSync> attach(const std::vector<torch::Tensor>& params) { return nullptr; }
  /// Element-wise sum over ranks, in place.
  virtual void sum(std::vector<double>& values) {}
  virtual void barrier() {}
  /// Fails on every rank, naming the ranks that differ, unless `value` is the same on all.
  virtual void check_same(const std::string& what, const std::string& value) {}
  /// Rank 0's `bytes` on every rank (what the others pass is ignored).
  virtual std::string share(const std::string& bytes) { return bytes; }
  /// Seconds spent blocked on gradient all-reduce since the last call.
  virtual double take_wait_seconds() { return 0; }
};

/// The single-process TrainSync.
TrainSync& single_process();

}  // namespace effort
