#include "framework/eval/consistency.h"

#include <yaml-cpp/yaml.h>

#include <map>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_registry.h"
#include "framework/motion/npy.h"

namespace effort {

std::vector<EvalPrompt> load_eval_prompts(const std::string& path) {
  std::vector<EvalPrompt> out;
  try {
    YAML::Node root = YAML::Load(read_file(path));
    if (!root.IsMap()) throw Error(ErrorCode::kInvalidArgument, path, "expected {category: [prompt, ...]}");
    for (auto it = root.begin(); it != root.end(); ++it) {
      const YAML::Node prompts = it->second;  // a copy: `it->` yields a temporary proxy
      for (const auto& p : prompts) out.push_back({p.as<std::string>(), it->first.as<std::string>()});
    }
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, path, std::string("malformed prompts file: ") + e.what());
  }
  if (out.empty()) throw Error(ErrorCode::kInvalidArgument, path, "lists no prompts");
  return out;
}

bool controlled(const Spearman& s) { return s.defined && s.p < 0.05 && s.rho > 0.5; }

std::vector<std::pair<double, double>> seed_means(const std::vector<EvalSample>& samples, const std::function<double(const EvalSample&)>& value) {
  std::map<double, std::pair<double, int>> by_scale;
  for (const auto& s : samples) {
    auto& e = by_scale[s.scale];
    e.first += value(s);
    e.second += 1;
  }
  std::vector<std::pair<double, double>> out;
  for (const auto& [scale, e] : by_scale) out.push_back({scale, e.first / e.second});
  return out;
}

PromptConsistency prompt_consistency(const EvalPrompt& prompt, const std::vector<EvalSample>& samples) {
  PromptConsistency pc;
  pc.prompt = prompt;
  pc.samples = samples;
  if (samples.empty()) return pc;
  for (const auto& r : samples[0].effort.regions) pc.regions.push_back(r.name);
  // Seed-averaged points, one per scale (the paper's trend plots).
  std::vector<double> scales, all_scales;
  for (const auto& [scale, mean] : seed_means(samples, [](const EvalSample&) { return 0.0; })) scales.push_back(scale);
  for (const auto& s : samples) all_scales.push_back(s.scale);
  auto mean_of = [&](const std::function<double(const EvalSample&)>& get) {
    std::vector<double> out;
    for (const auto& [scale, mean] : seed_means(samples, get)) out.push_back(mean);
    return out;
  };
  auto every = [&](auto get) {
    std::vector<double> out;
    for (const auto& s : samples) out.push_back(get(s));
    return out;
  };
  for (size_t g = 0; g < pc.regions.size(); ++g) {
    auto peak = [g](const EvalSample& s) { return s.effort.regions[g].peak; };
    auto coll = [g](const EvalSample& s) { return s.effort.regions[g].collective; };
    pc.peak.push_back(spearman(scales, mean_of(peak)));
    pc.collective.push_back(spearman(scales, mean_of(coll)));
    pc.peak_all.push_back(spearman(all_scales, every(peak)));
    pc.collective_all.push_back(spearman(all_scales, every(coll)));
  }
  pc.weight = spearman(scales, mean_of([](const EvalSample& s) { return s.laban.weight; }));
  pc.time = spearman(scales, mean_of([](const EvalSample& s) { return s.laban.time; }));
  pc.flow = spearman(scales, mean_of([](const EvalSample& s) { return s.laban.flow; }));
  return pc;
}

Consistency summarise(std::vector<PromptConsistency> prompts) {
  Consistency c;
  c.prompts = std::move(prompts);
  double pairs = 0, peak = 0, coll = 0, peak_all = 0, coll_all = 0, w = 0, t = 0, f = 0;
  for (const auto& p : c.prompts) {
    for (size_t g = 0; g < p.regions.size(); ++g) {
      pairs += 1;
      peak += controlled(p.peak[g]);
      coll += controlled(p.collective[g]);
      peak_all += controlled(p.peak_all[g]);
      coll_all += controlled(p.collective_all[g]);
    }
    w += controlled(p.weight);
    t += controlled(p.time);
    f += controlled(p.flow);
  }
  const double n = static_cast<double>(c.prompts.size());
  auto pct = [](double a, double b) { return b > 0 ? 100 * a / b : 0.0; };
  c.peak_pct = pct(peak, pairs);
  c.collective_pct = pct(coll, pairs);
  c.peak_pct_all = pct(peak_all, pairs);
  c.collective_pct_all = pct(coll_all, pairs);
  c.weight_pct = pct(w, n);
  c.time_pct = pct(t, n);
  c.flow_pct = pct(f, n);
  return c;
}

std::string spearman_json(const Spearman& s) {
  std::ostringstream os;
  os.precision(10);
  os << "{\"rho\":" << s.rho << ",\"p\":" << s.p << ",\"n\":" << s.n << ",\"exact\":" << (s.exact ? "true" : "false")
     << ",\"controlled\":" << (controlled(s) ? "true" : "false") << "}";
  return os.str();
}

namespace {
void put(std::ostringstream& os, const Spearman& s) { os << spearman_json(s); }
}  // namespace

std::string Consistency::to_json() const {
  std::ostringstream os;
  os.precision(10);
  os << "{\"structural\":{\"peak_pct\":" << peak_pct << ",\"collective_pct\":" << collective_pct << ",\"peak_pct_all\":" << peak_pct_all
     << ",\"collective_pct_all\":" << collective_pct_all << "},\"laban\":{\"weight_pct\":" << weight_pct << ",\"time_pct\":" << time_pct
     << ",\"flow_pct\":" << flow_pct << "},\"per_prompt\":[";
  for (size_t i = 0; i < prompts.size(); ++i) {
    const auto& p = prompts[i];
    os << (i ? "," : "") << "{\"prompt\":" << json_string(p.prompt.text) << ",\"category\":" << json_string(p.prompt.category) << ",\"regions\":{";
    for (size_t g = 0; g < p.regions.size(); ++g) {
      os << (g ? "," : "") << json_string(p.regions[g]) << ":{\"peak\":";
      put(os, p.peak[g]);
      os << ",\"collective\":";
      put(os, p.collective[g]);
      os << ",\"peak_all\":";
      put(os, p.peak_all[g]);
      os << ",\"collective_all\":";
      put(os, p.collective_all[g]);
      os << "}";
    }
    os << "},\"laban\":{\"weight\":";
    put(os, p.weight);
    os << ",\"time\":";
    put(os, p.time);
    os << ",\"flow\":";
    put(os, p.flow);
    os << "},\"samples\":[";
    for (size_t k = 0; k < p.samples.size(); ++k) {
      const auto& s = p.samples[k];
      os << (k ? "," : "") << "{\"scale\":" << s.scale << ",\"seed\":" << s.seed << ",\"peak\":[";
      for (size_t g = 0; g < s.effort.regions.size(); ++g) os << (g ? "," : "") << s.effort.regions[g].peak;
      os << "],\"collective\":[";
      for (size_t g = 0; g < s.effort.regions.size(); ++g) os << (g ? "," : "") << s.effort.regions[g].collective;
      os << "],\"weight\":" << s.laban.weight << ",\"time\":" << s.laban.time << ",\"flow\":" << s.laban.flow << "}";
    }
    os << "]}";
  }
  os << "]}";
  return os.str();
}

namespace {
using Cells = std::vector<std::vector<std::string>>;
EFFORT_PROTOCOL((ProtocolInfo{
    "consistency",
    true, {"prompts"},
    {ReportColumns{"control", 20, {"struct. peak %", "struct. coll. %", "Weight %", "Flow %", "Time %"},
                   [](const YAML::Node& c) {
                     return Cells{{report_number(c, {"structural", "peak_pct"}, 1), report_number(c, {"structural", "collective_pct"}, 1),
                                   report_number(c, {"laban", "weight_pct"}, 1), report_number(c, {"laban", "flow_pct"}, 1),
                                   report_number(c, {"laban", "time_pct"}, 1)}};
                   }},
     ReportColumns{"selectivity", 10, {"all-sample peak %", "all-sample coll. %"}, [](const YAML::Node& c) {
                     return Cells{{report_number(c, {"structural", "peak_pct_all"}, 1), report_number(c, {"structural", "collective_pct_all"}, 1)}};
                   }}}}));
}  // namespace

}  // namespace effort
