#pragma once
// A rank's membership of a data-parallel job: a c10d store (TCPStore hosted by rank 0, or a
// FileStore) for rendezvous and waiting, and a c10d ProcessGroupGloo for the collectives. It is
// the TrainSync the trainer uses when WORLD_SIZE > 1.
//
// Failure is never a silent hang: every rank beats a heartbeat counter in the store once a
// second; waits on the store watch those counters and collectives time out after
// `timeout_s`, and either way the error names the rank that stopped.
#include <memory>

#include "framework/distributed/dist_settings.h"
#include "framework/train/train_sync.h"

namespace effort {

/// One rank of a job over Gloo; construction is the rendezvous.
class DistGroup : public TrainSync {
 public:
  explicit DistGroup(const DistSettings& settings);
  ~DistGroup() override;
  int rank() const override;
  int world() const override;
  void broadcast(torch::nn::Module& module) override;
  std::unique_ptr<GradientSync> attach(const std::vector<torch::Tensor>& params) override;
  void sum(std::vector<double>& values) override;
  void barrier() override;
  void check_same(const std::string& what, const std::string& value) override;
  std::string share(const std::string& bytes) override;
  double take_wait_seconds() override;
  /// A last barrier, then the heartbeat stops; call once training is over on every rank.
  void close();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace effort
