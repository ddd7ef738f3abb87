#pragma once
// `effort train`: stage 1 (VAE) and stage 2 (text encoder + denoiser) of an experiment, into a
// run directory that `effort sample` reads back.
#include <string>

#include "framework/core/config.h"

namespace effort {

/// Trains `stage` ("all", "vae" or "denoiser") of a validated experiment into `run_dir`.
void train_experiment(Config config, const std::string& run_dir, const std::string& stage, bool resume);

}  // namespace effort
