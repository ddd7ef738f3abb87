// The README's performance table, made from the results file every bench appends to
// (bench_results.h): the latest value of each figure per bench and parameters, with the machine,
// BLAS kernel and commit it was measured on, as a Markdown table.
// Usage: bench_table [RESULTS.jsonl] [--bench NAME]... [--figure TEXT] [--except TEXT]...
//   RESULTS defaults to runs/bench/results.jsonl; --figure keeps figures containing TEXT, --except
//   drops them (the per-phase profiles, say).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "framework/core/error.h"
#include "framework/core/json.h"

using namespace effort;

namespace {

std::string compact(const Json& params) {
  std::string out;
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (!out.empty()) out += ", ";
    out += it.key() + "=" + (it->is_string() ? it->get<std::string>() : it->dump());
  }
  return out;
}

std::string number(double v) {
  char buf[64];
  const double a = v < 0 ? -v : v;
  std::snprintf(buf, sizeof buf, a >= 100 ? "%.1f" : a >= 1 ? "%.3f" : "%.4f", v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string path = "runs/bench/results.jsonl", figure_filter;
    std::vector<std::string> benches, except;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if ((a == "--bench" || a == "--except") && i + 1 < argc)
        (a == "--bench" ? benches : except).emplace_back(argv[++i]);
      else if (a == "--figure" && i + 1 < argc)
        figure_filter = argv[++i];
      else if (a.rfind("--", 0) == 0)
        throw Error(ErrorCode::kInvalidArgument, a, "unknown option (--bench NAME, --figure TEXT, --except TEXT)");
      else
        path = a;
    }
    std::ifstream in(path);
    if (!in) throw Error(ErrorCode::kNotFound, path, "no results file (run a bench first)");
    // Keyed by (bench, figure, parameters): the line written last wins.
    std::map<std::tuple<std::string, std::string, std::string>, Json> latest;
    std::vector<std::tuple<std::string, std::string, std::string>> order;
    int line_no = 0;
    for (std::string line; std::getline(in, line);) {
      ++line_no;
      if (line.empty()) continue;
      Json j = parse_json(line, path + ":" + std::to_string(line_no));
      const std::string bench = json_text(j, "bench", ""), figure = json_text(j, "figure", "");
      if (!benches.empty() && std::find(benches.begin(), benches.end(), bench) == benches.end()) continue;
      if (!figure_filter.empty() && figure.find(figure_filter) == std::string::npos) continue;
      if (std::any_of(except.begin(), except.end(),
                      [&](const std::string& e) { return figure.find(e) != std::string::npos; }))
        continue;
      auto key = std::make_tuple(bench, figure, compact(j.value("params", Json::object())));
      if (!latest.count(key)) order.push_back(key);
      latest[key] = j;
    }
    std::printf("| bench | figure | settings | value | machine | BLAS kernel | commit | measured |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (const auto& key : order) {
      const Json& j = latest[key];
      const Json m = j.value("machine", Json::object());
      std::printf("| %s | %s | %s | %s %s | %s cores, %s | %s | %s | %s |\n", std::get<0>(key).c_str(),
                  std::get<1>(key).c_str(), std::get<2>(key).c_str(), number(json_double(j, "value")).c_str(),
                  json_text(j, "unit", "").c_str(), m.value("cores", Json(0)).dump().c_str(),
                  json_text(m, "cpu", "?").c_str(), json_text(m, "blas_kernel", "?").c_str(),
                  json_text(m, "commit", "?").c_str(), json_text(j, "time", "?").c_str());
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_table: %s\n", e.what());
    return 1;
  }
}
