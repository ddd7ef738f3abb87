#include "framework/motion/effort_normaliser.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <sstream>

#include "framework/core/error.h"

namespace effort {

std::vector<PerMetric<float>> EffortNormaliser::relative(const EffortTable& t) const {
  std::vector<PerMetric<float>> out;
  const double steps = std::max(1, t.frames - 1);
  for (size_t g = 0; g < regions.size(); ++g) {
    out.push_back({static_cast<float>(t.regions[g].peak / peak[g]),
                   static_cast<float>(t.regions[g].collective / (collective_per_frame[g] * steps))});
  }
  return out;
}

EffortTable EffortNormaliser::absolute(const std::vector<PerMetric<float>>& rel, int frames) const {
  EffortTable t;
  t.frames = frames;
  for (size_t g = 0; g < regions.size(); ++g)
    t.regions.push_back(
        {regions[g], rel[g].peak * peak[g], rel[g].collective * collective_per_frame[g] * std::max(1, frames - 1)});
  return t;
}

std::string EffortNormaliser::to_yaml(const std::string& comment) const {
  std::ostringstream os;
  os.precision(9);
  os << "# " << comment << "\n";
  for (size_t g = 0; g < regions.size(); ++g)
    os << regions[g] << ": {peak: " << peak[g] << ", collective_per_frame: " << collective_per_frame[g] << "}\n";
  return os.str();
}

EffortNormaliser EffortNormaliser::from_yaml(const std::string& text, const std::string& source) {
  EffortNormaliser n;
  try {
    YAML::Node root = YAML::Load(text);
    for (auto it = root.begin(); it != root.end(); ++it) {
      n.regions.push_back(it->first.as<std::string>());
      n.peak.push_back(it->second["peak"].as<double>());
      n.collective_per_frame.push_back(it->second["collective_per_frame"].as<double>());
    }
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, source, std::string("malformed effort normalisation: ") + e.what());
  }
  if (n.regions.empty()) throw Error(ErrorCode::kInvalidArgument, source, "effort normalisation lists no regions");
  for (size_t g = 0; g < n.regions.size(); ++g)
    if (!(n.peak[g] > 0) || !(n.collective_per_frame[g] > 0))
      throw Error(ErrorCode::kInvalidArgument, source, "typical effort must be positive");
  return n;
}

double EffortNormaliser::mean_relative_peak(const EffortTable& t) const {
  double sum = 0;
  for (size_t g = 0; g < regions.size(); ++g) sum += t.regions[g].peak / peak[g];
  return regions.empty() ? 0 : sum / static_cast<double>(regions.size());
}

EffortNormaliser EffortNormaliser::measure(const std::vector<EffortTable>& tables, const Grouping& g) {
  EffortNormaliser n;
  n.regions = g.group_names;
  n.peak.assign(g.groups.size(), 0);
  n.collective_per_frame.assign(g.groups.size(), 0);
  for (const EffortTable& t : tables) {
    for (size_t k = 0; k < g.groups.size(); ++k) {
      n.peak[k] += t.regions[k].peak;
      n.collective_per_frame[k] += t.regions[k].collective / std::max(1, t.frames - 1);
    }
  }
  const double count = static_cast<double>(std::max<size_t>(1, tables.size()));
  for (size_t k = 0; k < g.groups.size(); ++k) {
    n.peak[k] = std::max(n.peak[k] / count, 1e-6);
    n.collective_per_frame[k] = std::max(n.collective_per_frame[k] / count, 1e-6);
  }
  return n;
}

EffortNormaliser EffortNormaliser::measure_max(const std::vector<EffortTable>& tables, const Grouping& g) {
  EffortNormaliser n;
  n.regions = g.group_names;
  n.peak.assign(g.groups.size(), 1e-6);
  n.collective_per_frame.assign(g.groups.size(), 1e-6);
  for (const EffortTable& t : tables)
    for (size_t k = 0; k < g.groups.size() && k < t.regions.size(); ++k) {
      n.peak[k] = std::max(n.peak[k], t.regions[k].peak);
      n.collective_per_frame[k] =
          std::max(n.collective_per_frame[k], t.regions[k].collective / std::max(1, t.frames - 1));
    }
  return n;
}

}  // namespace effort
