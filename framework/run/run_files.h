#pragma once
// The files beside the weights in a run directory, written by `effort train` and read by
// `effort sample`: resolved config, normalisation statistics, skeleton and baseline effort.
#include <string>

#include "framework/core/config.h"
#include "framework/data/dataset.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// Also RUN/plugins.yaml: each plugin library the config names, with its SHA-256.
void write_run_files(const Config& config, const std::string& run_dir, const Dataset& train);
/// Checks the plugin libraries a run was trained with (its config.yaml loads them): a missing one
/// is an error naming it, a changed one (another SHA-256) a warning.
void check_run_plugins(const std::string& run_dir);
/// The skeleton a run was trained on (RUN/skeleton.yaml; the built-in SMPL-22 for a run without one).
SkeletonDef run_skeleton(const std::string& run_dir);

}  // namespace effort
