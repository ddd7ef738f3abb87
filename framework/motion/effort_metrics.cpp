#include "framework/motion/effort_metrics.h"

#include <algorithm>
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"

namespace effort {

const RegionEffort& EffortTable::region(const std::string& name) const {
  for (const auto& r : regions)
    if (r.name == name) return r;
  std::vector<std::string> names;
  for (const auto& r : regions) names.push_back(r.name);
  throw Error("no region '" + name + "' in effort table" + did_you_mean(name, names));
}

Json EffortTable::to_json() const {
  Json groups = Json::object();
  for (const auto& r : regions)
    groups[r.name] = {{"peak", json_number(r.peak)}, {"collective", json_number(r.collective)}};
  return {{"fps", fps}, {"frames", frames}, {"groups", groups}};
}

std::string EffortTable::to_text() const {
  std::string s;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%-14s %12s %12s\n", "region", "peak", "collective");
  s += buf;
  for (const auto& r : regions) {
    std::snprintf(buf, sizeof buf, "%-14s %12.6f %12.6f\n", r.name.c_str(), r.peak, r.collective);
    s += buf;
  }
  return s;
}

EffortTable compute_effort(const Joints& j, const Grouping& g, int fps) {
  if (j.frames < 2) throw Error("effort metrics need at least 2 frames, got " + std::to_string(j.frames));
  for (const auto& group : g.groups)
    for (int joint : group)
      if (joint >= j.joints)
        throw Error("grouping '" + g.name + "' uses joint " + std::to_string(joint) + " but the motion has " +
                    std::to_string(j.joints) + " joints");
  EffortTable table;
  table.fps = fps;
  table.frames = j.frames;
  table.grouping = g.name;
  std::vector<double> diff(j.joints);
  table.regions.resize(g.groups.size());
  for (size_t k = 0; k < g.groups.size(); ++k) table.regions[k].name = g.group_names[k];
  for (int t = 0; t + 1 < j.frames; ++t) {
    for (int n = 0; n < j.joints; ++n) diff[n] = norm(j.at(t + 1, n) - j.at(t, n));
    for (size_t k = 0; k < g.groups.size(); ++k) {
      double mean = 0;
      for (int n : g.groups[k]) mean += diff[n];
      mean /= static_cast<double>(g.groups[k].size());
      table.regions[k].peak = std::max(table.regions[k].peak, mean);
      table.regions[k].collective += mean;
    }
  }
  return table;
}

}  // namespace effort
