#include "framework/data/content_speed.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "framework/core/error.h"
#include "framework/data/prepare.h"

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
  if (is_augmented_copy_id(s)) s = s.substr(3);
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

ContentSpeed ContentSpeed::measure(const std::vector<std::pair<std::string, double>>& id_and_mean_relative_peak) {
  std::map<std::string, std::vector<double>> by_content;
  std::vector<double> all;
  for (const auto& [id, rel] : id_and_mean_relative_peak) {
    by_content[content_of_motion_id(id)].push_back(rel);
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
  if (!(s.overall > 0) || !std::isfinite(s.overall))
    throw Error(ErrorCode::kInvalidArgument, source, "overall must be positive");
  for (const auto& kv : s.median)
    if (!(kv.second > 0) || !std::isfinite(kv.second))
      throw Error(ErrorCode::kInvalidArgument, source, "content '" + kv.first + "': median must be positive");
  return s;
}

}  // namespace effort
