#include "framework/eval/report.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>
#include <vector>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_registry.h"
#include "framework/motion/npy.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

struct PointEvals {
  std::string name, overrides, status;
  double best_val = -1;
  std::map<std::string, Json> evals;  // protocol -> its evaluation file
};

std::vector<PointEvals> read_sweep(const std::string& dir) {
  const std::string record = dir + "/sweep.json";
  if (!fs::exists(record))
    throw Error(ErrorCode::kNotFound, record,
                "no sweep record here (run `effort sweep EXP.yaml --run-dir " + dir + "` first)");
  const Json j = read_json_file(record);
  if (!j.is_object() || !j.contains("points") || !j["points"].is_array())
    throw Error(ErrorCode::kInvalidArgument, record, "has no points list");
  std::vector<PointEvals> out;
  for (const auto& p : j["points"]) {
    PointEvals e;
    if (!p.is_object() || !p.contains("name") || !p["name"].is_string())
      throw Error(ErrorCode::kInvalidArgument, record, "malformed point (no name): " + dump_json(p));
    e.name = p["name"].get<std::string>();
    e.overrides = json_text(p, "overrides");
    e.status = json_text(p, "status");
    e.best_val = p.contains("best_val") && p["best_val"].is_number() ? p["best_val"].get<double>() : -1;
    for (const ProtocolInfo* proto : protocols::all()) {
      if (!proto->per_run) continue;  // not written per point
      std::string path = dir + "/" + e.name + "/eval/" + proto->name + ".json";
      if (!fs::exists(path)) continue;
      e.evals[proto->name] = read_json_file(path);
    }
    out.push_back(e);
  }
  return out;
}

/// One table of the report; its columns are the registered protocols' (protocol_registry.h).
struct Table {
  const char* id;
  const char* caption;
  bool best_val;  // a column of the point's best validation loss after its name
};

const Table kTables[] = {
    {"control",
     "Effort control (paper Table S2 analogue). MAE: peak in m/frame at 20 fps, collective in m; each test clip "
     "generated from its own effort "
     "(in brackets: from the typical effort). Monotonicity: share of (prompt, region) pairs, or of prompts for Laban, "
     "with p < 0.05 and rho > 0.5 "
     "over the seed-averaged scales 0.7 .. 1.3.",
     true},
    {"selectivity",
     "Structural monotonicity over every sample (not seed-averaged), and selectivity: one region scaled, the others at "
     "1; target rho (mean "
     "Spearman of the scaled region), leakage (mean |rho| of the other regions), the same over the regions not riding "
     "on the target, and the "
     "target's gain from the smallest scale to the largest.",
     false},
    {"elasticity",
     "Selectivity by elasticity: the slope of log(effort) on log(scale) with seed fixed effects; leakage = the other "
     "regions' mean |slope| over "
     "the target's (95 % bootstrap interval over prompts and seeds).",
     false},
    {"quality",
     "Text-motion quality (paper Table S3; `effort eval standard`): FID, R-precision top-3 and MM-Dist on the "
     "evaluator's embeddings, Diversity, "
     "MultiModality, foot skating (m/frame), jerk (m/s^3) and the effort MAE of the same motions (peak m/frame, "
     "collective m), each the mean "
     "over repeats (+- T2M's 95 % interval for FID).",
     false},
};

void write_table(std::ostream& os, const Table& t, const std::vector<PointEvals>& points) {
  struct Part {
    const ProtocolInfo* proto;
    const ReportColumns* columns;
  };
  std::vector<Part> parts;
  for (const ProtocolInfo* proto : protocols::all())
    for (const auto& c : proto->report)
      if (c.table == t.id) parts.push_back({proto, &c});
  std::stable_sort(parts.begin(), parts.end(),
                   [](const Part& a, const Part& b) { return a.columns->order < b.columns->order; });
  if (parts.empty()) return;
  std::vector<std::string> headers{"point"};
  if (t.best_val) headers.push_back("best val");
  for (const auto& part : parts)
    headers.insert(headers.end(), part.columns->headers.begin(), part.columns->headers.end());
  os << (&t == &kTables[0] ? "" : "\n") << t.caption << "\n\n|";
  for (const auto& h : headers) os << " " << h << " |";
  os << "\n|";
  for (size_t k = 0; k < headers.size(); ++k) os << " --- |";
  os << "\n";
  for (const auto& p : points) {
    std::vector<std::vector<std::vector<std::string>>> cells;  // part -> rows -> cells
    size_t rows = 0;
    for (const auto& part : parts) {
      auto it = p.evals.find(part.proto->name);
      cells.push_back(part.columns->rows(it == p.evals.end() ? Json() : it->second));
      for (auto& row : cells.back()) row.resize(part.columns->headers.size(), "-");
      rows = std::max(rows, cells.back().size());
    }
    if (rows == 0) continue;  // a file with no rows (an empty `rows:` list) shows no line
    for (size_t r = 0; r < rows; ++r) {
      os << "| " << p.name << " |";
      if (t.best_val) os << " " << (p.best_val >= 0 ? fixed(p.best_val, 4) : "-") << " |";
      for (size_t k = 0; k < parts.size(); ++k)
        for (size_t c = 0; c < parts[k].columns->headers.size(); ++c)
          os << " " << (r < cells[k].size() ? cells[k][r][c] : "-") << " |";
      os << "\n";
    }
  }
}

}  // namespace

std::string sweep_report_markdown(const std::string& dir) {
  auto points = read_sweep(dir);
  std::ostringstream os;
  for (const Table& t : kTables) write_table(os, t, points);
  return os.str();
}

std::string sweep_report_json(const std::string& dir) {
  Json points = Json::array();
  for (const auto& p : read_sweep(dir)) {
    Json evals = Json::object();
    for (const auto& [proto, doc] : p.evals) evals[proto] = doc;
    points.push_back({{"name", p.name},
                      {"overrides", p.overrides},
                      {"status", p.status},
                      {"best_val", p.best_val},
                      {"evals", evals}});
  }
  return dump_json(Json{{"sweep_dir", dir}, {"points", points}}, 1) + "\n";
}

}  // namespace effort
