#include "framework/data/content_speed.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "framework/core/error.h"
#include "framework/data/prepare.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"

namespace effort {

namespace {

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

std::string content_of_motion_id(const std::string& id) {
  std::string s = id;
  if (is_speed_variant_id(s) || is_still_copy_id(s)) s = s.substr(3);
  // Windows of a long clip: "_w" and digits at the end.
  size_t w = s.rfind("_w");
  if (w != std::string::npos && w + 2 < s.size() &&
      std::all_of(s.begin() + static_cast<long>(w) + 2, s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    s = s.substr(0, w);
  return labels_from_name(s + ".bvh").content;
}

double ContentSpeed::speed(const std::string& motion_id, double mean_relative_peak) const {
  auto it = median.find(content_of_motion_id(motion_id));
  return mean_relative_peak / (it == median.end() ? overall : it->second);
}

ContentSpeed ContentSpeed::measure(const Dataset& originals, const Grouping& g, const std::vector<double>& typical_peak) {
  if (typical_peak.size() != g.groups.size())
    throw Error("content speed: " + std::to_string(typical_peak.size()) + " typical peaks for " + std::to_string(g.groups.size()) + " regions");
  std::map<std::string, std::vector<double>> by_content;
  std::vector<double> all;
  for (size_t i = 0; i < originals.size(); ++i) {
    EffortTable t = compute_effort(hml::recover_from_ric(originals.item(i).features), g);
    double rel = 0;
    for (size_t k = 0; k < g.groups.size(); ++k) rel += t.regions[k].peak / typical_peak[k];
    rel /= static_cast<double>(g.groups.size());
    by_content[content_of_motion_id(originals.item(i).id)].push_back(rel);
    all.push_back(rel);
  }
  ContentSpeed s;
  if (all.empty()) return s;
  s.overall = std::max(median_of(all), 1e-6);
  for (auto& kv : by_content)
    if (static_cast<int>(kv.second.size()) >= kMinMotions) s.median[kv.first] = std::max(median_of(kv.second), 1e-6);
  return s;
}

std::string ContentSpeed::to_yaml() const {
  std::ostringstream os;
  os.precision(12);
  os << "# Adverb captions: median mean-relative-peak effort per content label (training originals).\n"
     << "overall: " << overall << "\ncontents:\n";
  for (const auto& kv : median) os << "  \"" << kv.first << "\": " << kv.second << "\n";
  if (median.empty()) os << "  {}\n";
  return os.str();
}

ContentSpeed ContentSpeed::from_yaml(const std::string& text, const std::string& source) {
  ContentSpeed s;
  try {
    YAML::Node n = YAML::Load(text);
    s.overall = n["overall"].as<double>();
    if (n["contents"] && n["contents"].IsMap())
      for (auto it = n["contents"].begin(); it != n["contents"].end(); ++it)
        s.median[it->first.as<std::string>()] = it->second.as<double>();
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, source, std::string("malformed content speed table: ") + e.what());
  }
  if (!(s.overall > 0) || !std::isfinite(s.overall)) throw Error(ErrorCode::kInvalidArgument, source, "overall must be positive");
  for (const auto& kv : s.median)
    if (!(kv.second > 0) || !std::isfinite(kv.second))
      throw Error(ErrorCode::kInvalidArgument, source, "content '" + kv.first + "': median must be positive");
  return s;
}

}  // namespace effort
