#include "framework/eval/report.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <initializer_list>
#include <map>
#include <sstream>
#include <vector>

#include "framework/core/error.h"
#include "framework/core/strings.h"
#include "framework/motion/npy.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

struct PointEvals {
  std::string name, overrides, status;
  double best_val = -1;
  YAML::Node consistency, selectivity, mae, modulation, standard;
  std::map<std::string, std::string> raw;  // protocol -> the file's text, for --json
};

YAML::Node load_json(const std::string& path, std::string* raw) {
  std::string text = read_file(path);
  if (raw) *raw = text;
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, path, std::string("malformed evaluation file: ") + e.what());
  }
}

std::vector<PointEvals> read_sweep(const std::string& dir) {
  const std::string record = dir + "/sweep.json";
  if (!fs::exists(record)) throw Error(ErrorCode::kNotFound, record, "no sweep record here (run `effort sweep EXP.yaml --run-dir " + dir + "` first)");
  YAML::Node j = load_json(record, nullptr);
  if (!j["points"] || !j["points"].IsSequence()) throw Error(ErrorCode::kInvalidArgument, record, "has no points list");
  std::vector<PointEvals> out;
  for (const auto& p : j["points"]) {
    PointEvals e;
    try {
      e.name = p["name"].as<std::string>();
      e.overrides = p["overrides"].as<std::string>("");
      e.status = p["status"].as<std::string>("");
      e.best_val = p["best_val"].as<double>(-1);
    } catch (const YAML::Exception& ex) {
      throw Error(ErrorCode::kInvalidArgument, record, std::string("malformed point: ") + ex.what());
    }
    for (const char* proto : {"consistency", "selectivity", "effort-mae", "modulation", "standard"}) {
      std::string path = dir + "/" + e.name + "/eval/" + proto + ".json";
      if (!fs::exists(path)) continue;
      YAML::Node n = load_json(path, &e.raw[proto]);
      if (std::string(proto) == "consistency") e.consistency = n;
      else if (std::string(proto) == "selectivity") e.selectivity = n;
      else if (std::string(proto) == "effort-mae") e.mae = n;
      else if (std::string(proto) == "modulation") e.modulation = n;
      else e.standard = n;
    }
    out.push_back(e);
  }
  return out;
}

/// The number at a path of keys, formatted, or "-" where the file (or the key) is absent.
std::string num(const YAML::Node& root, std::initializer_list<const char*> path, int digits) {
  // Looked up through const nodes: a non-const operator[] would add the key to the tree, and
  // assignment would overwrite the node's content (yaml-cpp nodes are references).
  YAML::Node n;
  n.reset(root);
  for (const char* key : path) {
    const YAML::Node& cur = n;
    if (!cur.IsMap() || !cur[key]) return "-";
    n.reset(cur[key]);
  }
  if (!n.IsScalar()) return "-";
  try {
    return fixed(n.as<double>(), digits);
  } catch (const YAML::Exception&) {
    return "-";
  }
}

}  // namespace

std::string sweep_report_markdown(const std::string& dir) {
  auto points = read_sweep(dir);
  std::ostringstream os;
  os << "Effort control (paper Table S2 analogue). MAE: peak in m/frame at 20 fps, collective in m; "
        "each test clip generated from its own effort (in brackets: from the typical effort). "
        "Monotonicity: share of (prompt, region) pairs, or of prompts for Laban, with p < 0.05 and rho > 0.5 "
        "over the seed-averaged scales 0.7 .. 1.3.\n\n";
  os << "| point | best val | MAE peak | MAE coll. | struct. peak % | struct. coll. % | Weight % | Flow % | Time % |\n";
  os << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : points) {
    const YAML::Node& c = p.consistency;
    auto mae = [&](const char* metric, int digits) {
      std::string asked = num(p.mae, {"requested", metric}, digits);
      return asked == "-" ? asked : asked + " (" + num(p.mae, {"typical", metric}, digits) + ")";
    };
    os << "| " << p.name << " | " << (p.best_val >= 0 ? fixed(p.best_val, 4) : "-") << " | " << mae("peak", 4) << " | " << mae("collective", 3) << " | "
       << num(c, {"structural", "peak_pct"}, 1) << " | " << num(c, {"structural", "collective_pct"}, 1) << " | " << num(c, {"laban", "weight_pct"}, 1)
       << " | " << num(c, {"laban", "flow_pct"}, 1) << " | " << num(c, {"laban", "time_pct"}, 1) << " |\n";
  }
  os << "\nStructural monotonicity over every sample (not seed-averaged), and selectivity: one region scaled, the others at 1; "
        "target rho (mean Spearman of the scaled region), leakage (mean |rho| of the other regions), the same over the regions not "
        "riding on the target, and the target's gain from the smallest scale to the largest.\n\n";
  os << "| point | all-sample peak % | all-sample coll. % | target rho peak | leakage peak | target rho coll. | leakage coll. | uncarried leak. peak | gain peak "
        "| selective peak % | modulation |\n";
  os << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : points) {
    const YAML::Node& c = p.consistency;
    const YAML::Node& s = p.selectivity;
    std::string mod = "-";
    if (p.modulation.IsMap() && p.modulation["passed"] && p.modulation["judged"])
      mod = p.modulation["passed"].as<std::string>() + " of " + p.modulation["judged"].as<std::string>() + " pass";
    os << "| " << p.name << " | " << num(c, {"structural", "peak_pct_all"}, 1) << " | " << num(c, {"structural", "collective_pct_all"}, 1) << " | "
       << num(s, {"summary", "target_peak_rho"}, 3) << " | " << num(s, {"summary", "leakage_peak"}, 3) << " | " << num(s, {"summary", "target_collective_rho"}, 3)
       << " | " << num(s, {"summary", "leakage_collective"}, 3) << " | " << num(s, {"summary", "leakage_uncarried_peak"}, 3) << " | "
       << num(s, {"summary", "gain_peak"}, 2) << " | " << num(s, {"summary", "controlled_peak_pct"}, 1) << " | " << mod << " |\n";
  }
  os << "\nSelectivity by elasticity: the slope of log(effort) on log(scale) with seed fixed effects; leakage = the other regions' mean "
        "|slope| over the target's (95 % bootstrap interval over prompts and seeds).\n\n";
  os << "| point | target slope peak | target slope coll. | leakage peak | leakage coll. |\n| --- | --- | --- | --- | --- |\n";
  for (const auto& p : points) {
    auto est = [&](const char* key, int digits) {
      std::string v = num(p.selectivity, {"summary", "elasticity", key, "value"}, digits);
      return v == "-" ? v : v + " [" + num(p.selectivity, {"summary", "elasticity", key, "lo"}, digits) + ", " +
                              num(p.selectivity, {"summary", "elasticity", key, "hi"}, digits) + "]";
    };
    os << "| " << p.name << " | " << est("target_peak", 3) << " | " << est("target_collective", 3) << " | " << est("leakage_peak", 3) << " | "
       << est("leakage_collective", 3) << " |\n";
  }
  os << "\nText-motion quality (paper Table S3; `effort eval standard`): FID, R-precision top-3 and MM-Dist on the evaluator's "
        "embeddings, Diversity, MultiModality, foot skating (m/frame), jerk (m/s^3) and the effort MAE of the same motions "
        "(peak m/frame, collective m), each the mean over repeats (+- T2M's 95 % interval for FID).\n\n";
  os << "| point | motions | FID | top-3 | MM-Dist | Diversity | MultiModality | skating | jerk | MAE peak | MAE coll. |\n";
  os << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : points) {
    const YAML::Node& st = p.standard;
    if (!st.IsMap() || !st["rows"] || !st["rows"].IsSequence()) {
      os << "| " << p.name << " | - | - | - | - | - | - | - | - | - | - |\n";
      continue;
    }
    for (const auto& row : st["rows"]) {
      const std::string fid = num(row, {"fid", "mean"}, 3);
      os << "| " << p.name << " | " << row["name"].as<std::string>("") << " | " << (fid == "-" ? fid : fid + " +- " + num(row, {"fid", "half"}, 3))
         << " | " << num(row, {"top3", "mean"}, 3) << " | " << num(row, {"mm_dist", "mean"}, 3) << " | " << num(row, {"diversity", "mean"}, 3) << " | "
         << num(row, {"multimodality", "mean"}, 3) << " | " << num(row, {"plausibility", "foot_skate", "mean"}, 4) << " | "
         << num(row, {"plausibility", "jerk", "mean"}, 1) << " | " << num(row, {"effort_mae", "peak", "mean"}, 4) << " | "
         << num(row, {"effort_mae", "collective", "mean"}, 3) << " |\n";
    }
  }
  return os.str();
}

std::string sweep_report_json(const std::string& dir) {
  auto points = read_sweep(dir);
  std::ostringstream os;
  os.precision(10);
  os << "{\"sweep_dir\":" << json_string(dir) << ",\"points\":[";
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    os << (i ? ",\n" : "\n") << "{\"name\":" << json_string(p.name) << ",\"overrides\":" << json_string(p.overrides) << ",\"status\":" << json_string(p.status)
       << ",\"best_val\":" << p.best_val << ",\"evals\":{";
    size_t k = 0;
    for (const auto& [proto, text] : p.raw) os << (k++ ? "," : "") << json_string(proto) << ":" << trim(text);
    os << "}}";
  }
  os << "\n]}\n";
  return os.str();
}

}  // namespace effort
