#pragma once
// The training loop shared by both stages: AdamW, warm-up then step decay, gradient clipping,
// a progress line, metrics.jsonl, and atomic checkpoints (model, optimiser, step, RNG states)
// with the last N kept and the best by validation loss (through the run's CheckpointStore);
// `resume` picks up the newest complete one.
#include <torch/torch.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "framework/core/config_node.h"
#include "framework/core/schema.h"
#include "framework/run/checkpoint_store.h"
#include "framework/train/train_sync.h"

namespace effort {

/// One stage's optimisation settings (a `train.vae` or `train.denoiser` section).
struct TrainSettings {
  long steps = 1000;
  int batch_size = 32;
  double lr = 5e-4, beta1 = 0.9, beta2 = 0.99, weight_decay = 1e-6;
  long warmup = 100;
  std::vector<long> decay_at;
  double decay_factor = 0.1;
  double grad_clip = 1.0;
  long checkpoint_every = 500, val_every = 250, log_every = 50;
  int keep_last = 2;
  uint64_t seed = 0;  // with the step and the rank, seeds torch's generator at every step
  static TrainSettings from(const ConfigNode& node);
  double lr_at(long step) const;
};

/// The schema of a stage section, with that stage's default step count and learning rate.
Schema train_stage_schema(long steps, double lr);

class Trainer {
 public:
  /// Returns the loss of one step (graph attached); may fill named parts for the log.
  using StepFn = std::function<torch::Tensor(long step, std::map<std::string, double>& parts)>;
  using ValFn = std::function<double()>;

  /// With several ranks, `step` returns this rank's share of the global batch's loss and
  /// `validate` its share of the validation loss: the trainer sums both over ranks.
  Trainer(std::string dir, std::string label, TrainSettings settings, torch::nn::Module& module,
          TrainSync& sync = single_process());
  /// Extra state saved with every checkpoint.
  void set_extra_state(std::function<std::string()> get, std::function<void(const std::string&)> set);
  /// Runs to `settings.steps`; with `resume`, continues from the newest complete checkpoint in
  /// `dir` (an unreadable one is reported and the next older one taken).
  void run(const StepFn& step, const ValFn& validate, bool resume);
  double best_val() const { return best_val_; }
  long step() const { return step_; }

 private:
  void save_checkpoint(double val);
  void restore(const std::string& ckpt);
  std::string dir_, label_;
  TrainSettings s_;
  torch::nn::Module& module_;
  TrainSync& sync_;
  std::unique_ptr<GradientSync> grad_sync_;
  std::unique_ptr<torch::optim::AdamW> opt_;
  std::function<std::string()> get_extra_;
  std::function<void(const std::string&)> set_extra_;
  long step_ = 0;
  double best_val_ = 1e300;
  CheckpointStore store_;
};

}  // namespace effort
