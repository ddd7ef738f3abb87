#pragma once
// The `diffusion:` section of an experiment, declared once and read as typed fields: the
// trainer and the sampler build their noise schedule from it.
#include <string>

namespace effort {

class Config;
class NoiseSchedule;

/// The noise schedule an experiment trains and samples with.
struct DiffusionSettings {
  int steps = 1000;
  double beta_start = 0.00085, beta_end = 0.012;
  std::string schedule = "scaled_linear";
  /// The section of a validated experiment.
  static DiffusionSettings read(const Config& config);
  NoiseSchedule noise_schedule() const;
};

}  // namespace effort
