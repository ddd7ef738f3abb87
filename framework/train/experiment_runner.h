#pragma once
// `effort train`: stage 1 (VAE) and stage 2 (text encoder + denoiser) of an experiment, into a
// run directory that `effort sample` reads back.
#include <string>

#include "framework/core/config.h"
#include "framework/train/train_sync.h"

namespace effort {

/// Trains `stage` ("all", "vae", "denoiser" or "distill") of a validated experiment into `run_dir`;
/// with distill.after_training, "all" ends with the distill stage, the run's consistency student
/// in RUN/student (framework/train/distillation.h), which "distill" runs alone. With
/// several ranks each builds its shard of every global batch; rank 0 alone prepares and writes
/// the run folder (which every rank must see at the same path) while the others wait.
void train_experiment(Config config, const std::string& run_dir, const std::string& stage, bool resume,
                      TrainSync& sync = single_process());

}  // namespace effort
