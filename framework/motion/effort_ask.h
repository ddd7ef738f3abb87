#pragma once
// A resolved request's effort: one entry per region and metric, each a value and how it was
// asked for. Every part of the sampler reads a request's effort through this type, so "named or
// not" and "which metric of which region" are decided here once.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace effort {

/// One value per metric of a region: peak (index 0) and collective (index 1).
template <class T>
struct PerMetric {
  T peak{}, collective{};
  static constexpr int kCount = 2;
  T& operator[](int metric) { return metric == 0 ? peak : collective; }
  const T& operator[](int metric) const { return metric == 0 ? peak : collective; }
  bool operator==(const PerMetric& o) const { return peak == o.peak && collective == o.collective; }
  bool operator!=(const PerMetric& o) const { return !(*this == o); }
};

/// How one metric of a request was asked for: what its "requested" value means.
enum class Asked : uint8_t {
  kOverall,   // not named: the request's overall scale of the typical effort, as the model is conditioned
  kScale,     // named by the region's scale
  kAbsolute,  // named by an absolute value
  kStill,     // named 0: left to the model (not steered)
  kHeld,      // not named, under the effort term: held at the reference motion's value (the sampler sets it)
};
/// "overall", "scale", "absolute", "still", "held".
const char* asked_name(Asked a);
/// Named by a scale or an absolute value: the metrics the effort term steers toward the request.
/// The global scale names none, because "typical" is the training data's typical, which a
/// caption's own motion need not be (a wave's legs); a target of 0 is left to the model too:
/// steering a metric toward 0 only adds jitter (a stilled arm's peak x3.6 with it).
inline bool is_named(Asked a) { return a == Asked::kScale || a == Asked::kAbsolute; }

/// One metric of a request: its value relative to the run's typical effort (1 = typical) and
/// how it was asked for.
struct MetricAsk {
  float value = 1;
  Asked asked = Asked::kOverall;
  bool named() const { return is_named(asked); }
  bool operator==(const MetricAsk& o) const { return value == o.value && asked == o.asked; }
};

/// A request's effort, in the run's region order. Resolved once (resolve_request, or
/// RunSampler::resolve_edit for an edit) and never rewritten: what the sampler adds (held
/// metrics) is in its SteeringPlan.
struct EffortAsk {
  std::vector<PerMetric<MetricAsk>> regions;
  /// The request's overall scale of typical effort (what no region names).
  float scale = 1;

  /// `regions` regions, every metric at `scale` of typical, none named.
  static EffortAsk overall(size_t regions, float scale);
  size_t size() const { return regions.size(); }
  bool names_any() const;
  /// Whether every metric is named (nothing would be held at a reference motion).
  bool names_all() const;
  /// The values as the model is conditioned on them: [G * 2], (peak, collective) per region.
  std::vector<float> values() const;
  /// The values per region.
  std::vector<PerMetric<float>> relative() const;
  /// The mean relative peak over regions (the speed the adverb baseline phrases, as in training).
  double mean_peak() const;
  /// The same request with nothing named, every named metric at the overall scale (a still one
  /// stays still): the plain motion a request that names some metrics holds the others at.
  EffortAsk plain() const;
  bool operator==(const EffortAsk& o) const { return regions == o.regions && scale == o.scale; }
};

/// How each metric of a result was asked for, in the run's region order.
using AskedTable = std::vector<PerMetric<Asked>>;
/// A metric mask in the run's region order (the effort term's steered metrics, an edit's held ones).
using MetricMask = std::vector<PerMetric<bool>>;

}  // namespace effort
