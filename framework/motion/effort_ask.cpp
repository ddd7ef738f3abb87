#include "framework/motion/effort_ask.h"

namespace effort {

const char* asked_name(Asked a) {
  switch (a) {
    case Asked::kOverall:
      return "overall";
    case Asked::kScale:
      return "scale";
    case Asked::kAbsolute:
      return "absolute";
    case Asked::kStill:
      return "still";
    case Asked::kHeld:
      return "held";
  }
  return "overall";
}

EffortAsk EffortAsk::overall(size_t regions, float scale) {
  EffortAsk e;
  e.scale = scale;
  e.regions.assign(regions, PerMetric<MetricAsk>{{scale, Asked::kOverall}, {scale, Asked::kOverall}});
  return e;
}

bool EffortAsk::names_any() const {
  for (const auto& r : regions)
    if (r.peak.named() || r.collective.named()) return true;
  return false;
}

bool EffortAsk::names_all() const {
  for (const auto& r : regions)
    if (!r.peak.named() || !r.collective.named()) return false;
  return true;
}

std::vector<float> EffortAsk::values() const {
  std::vector<float> v;
  v.reserve(regions.size() * PerMetric<MetricAsk>::kCount);
  for (const auto& r : regions) v.push_back(r.peak.value), v.push_back(r.collective.value);
  return v;
}

std::vector<PerMetric<float>> EffortAsk::relative() const {
  std::vector<PerMetric<float>> v;
  v.reserve(regions.size());
  for (const auto& r : regions) v.push_back({r.peak.value, r.collective.value});
  return v;
}

double EffortAsk::mean_peak() const {
  if (regions.empty()) return 0;
  double s = 0;
  for (const auto& r : regions) s += r.peak.value;
  return s / static_cast<double>(regions.size());
}

EffortAsk EffortAsk::plain() const {
  EffortAsk p = *this;
  for (auto& r : p.regions)
    for (int m = 0; m < PerMetric<MetricAsk>::kCount; ++m)
      if (r[m].named()) r[m] = MetricAsk{scale, Asked::kOverall};
  return p;
}

}  // namespace effort
