#pragma once
// The typical effort of a run's training motions, which the model's effort input is relative to:
// peak per region, and collective per frame per region (so that a request of any length can be
// compared with "typical"). Plain C++: the CLI, the service and the evaluators all convert
// requests through it.
#include <string>
#include <vector>

#include "framework/motion/effort_ask.h"
#include "framework/motion/effort_metrics.h"

namespace effort {

/// Typical effort used to normalise the model's effort input: peak per region and collective
/// per frame per region (so a window of any length can be compared with "typical").
struct EffortNormaliser {
  std::vector<std::string> regions;
  std::vector<double> peak, collective_per_frame;
  /// Relative metrics of one motion per region: peak / typical, collective / (typical per frame * steps).
  std::vector<PerMetric<float>> relative(const EffortTable& t) const;
  /// The absolute table a relative request means for a motion of `frames` frames.
  EffortTable absolute(const std::vector<PerMetric<float>>& rel, int frames) const;
  EffortTable absolute(const EffortAsk& e, int frames) const { return absolute(e.relative(), frames); }
  std::string to_yaml(const std::string& comment =
                          "Typical effort of the training motions, used to normalise the model's effort input.") const;
  static EffortNormaliser from_yaml(const std::string& text, const std::string& source);
  /// Mean over regions of peak / typical peak: the one number the adverb baseline phrases.
  double mean_relative_peak(const EffortTable& t) const;
  /// Means over the effort tables of a dataset's motions (their full lengths).
  static EffortNormaliser measure(const std::vector<EffortTable>& tables, const Grouping& g);
  /// The largest peak and collective per frame of each region over the tables: the range of
  /// effort a run's training data holds (effort_range.yaml).
  static EffortNormaliser measure_max(const std::vector<EffortTable>& tables, const Grouping& g);
};

}  // namespace effort
