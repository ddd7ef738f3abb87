#pragma once
// `effort distill`: latent consistency distillation (MotionLCM, Dai et al. 2024; LCM, Luo et al.
// 2023) of a trained run's denoiser into a student that samples in 1 to 4 steps, conditioned on
// text and effort exactly as its teacher, with the guidance weight as an input. The student's run
// folder is a run like any other: `sample`, `serve`, `edit`, `transfer` and `eval` read it.
#include <string>

#include "framework/core/config.h"
#include "framework/train/train_sync.h"

namespace effort {

/// The student's experiment: the teacher run's config with `overrides` (distill.*, train.distill.*,
/// sampling.*, seed), the teacher recorded, the guidance weight an input of the denoiser, and
/// sampling at distill.max_steps at most; validated.
Config student_config(const std::string& teacher_dir, const std::vector<std::string>& overrides);

/// Trains the student of `config` (from student_config) into `run_dir`: the teacher's run files
/// and VAE copied, the student initialised from the teacher, then train.distill.steps of the
/// consistency loss through the one Trainer (checkpoints in RUN/distill, resumable, data-parallel
/// over `sync`), and the student's weights written where a run keeps its denoiser's.
void distill_run(Config config, const std::string& run_dir, bool resume, TrainSync& sync = single_process());

}  // namespace effort
