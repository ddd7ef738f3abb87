#pragma once
// The `sampling:` section of an experiment (a run's defaults of `effort sample`, and the effort
// term's settings), declared once in sampling_settings.cpp and read as typed fields.
#include <string>
#include <vector>

namespace effort {

class Config;

/// How a run samples unless a request says otherwise.
struct SamplingSettings {
  int steps = 50;
  double guidance = 7.5;
  double effort_guidance = 0;
  double effort_term = 0;
  double effort_term_from = 0;
  double effort_term_peak_softness = 0.05;
  double edit_skate_ceiling = 1;
  double consistency_noise = 1;
  /// The section of a validated experiment.
  static SamplingSettings read(const Config& config);
};

}  // namespace effort
