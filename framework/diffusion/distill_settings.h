#pragma once
// The `distill:` section of an experiment: how `effort distill` trains a few-step consistency
// student from a run (its teacher), and what the student's run then samples with. Declared once
// here, below both the trainer and the sampler, which read it as typed fields.
#include <string>

namespace effort {

class Config;

/// Latent consistency distillation's settings (framework/diffusion/consistency.h).
struct DistillSettings {
  std::string teacher;  // the teacher's run folder; set by `effort distill`, empty for a run that is no student
  int skip = 20;        // the skipping-step solver's interval: the grid is every skip-th timestep
  double ema = 0.95;    // the target network's EMA rate
  double guidance_min = 2, guidance_max = 8;  // the guidance weights the student learns (and serves)
  int max_steps = 4;                          // the student samples at 1..max_steps steps
  std::string loss = "huber";                 // l2 | huber (pseudo-Huber, as LCM)
  double huber_c = 0.001;
  /// The effort term's weight on the teacher's steps (0: its plain sampler): each row's every
  /// metric steered toward the row's own effort, so the student learns the steered ODE.
  double teacher_effort_term = 0;
  /// The share of rows whose effort condition names one region (drawn uniformly) at a factor of
  /// its own, log-uniform in [1 / region_scale_max, region_scale_max]: the requests of local
  /// control, which no training motion makes, so that the student learns the teacher's answer to them.
  double scaled_region_rows = 0;
  /// The weight of a loss on the student's own clean estimate: its effort's squared log error
  /// against its condition (the effort term's error), mean over the batch's rows.
  double effort_loss = 0;
  double region_scale_max = 2;
  /// `effort train` distils the run it trained into RUN/student once the denoiser is done (a
  /// sweep point's distill stage).
  bool after_training = false;
  bool student() const { return !teacher.empty(); }
  /// The section of a validated experiment; an Error naming the field on a range that is empty.
  static DistillSettings read(const Config& config);
};

}  // namespace effort
