#include "framework/eval/consistency.h"

#include <yaml-cpp/yaml.h>

#include <map>

#include "framework/core/error.h"
#include "framework/core/json.h"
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

std::vector<std::pair<double, double>> seed_means(const std::vector<EvalSample>& samples,
                                                  const std::function<double(const EvalSample&)>& value) {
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

Json spearman_json(const Spearman& s) {
  return {{"rho", json_number(s.rho)},
          {"p", json_number(s.p)},
          {"n", s.n},
          {"exact", s.exact},
          {"controlled", controlled(s)}};
}

Json Consistency::to_json() const {
  Json per_prompt = Json::array();
  for (const auto& p : prompts) {
    Json regions = Json::object();
    for (size_t g = 0; g < p.regions.size(); ++g)
      regions[p.regions[g]] = {{"peak", spearman_json(p.peak[g])},
                               {"collective", spearman_json(p.collective[g])},
                               {"peak_all", spearman_json(p.peak_all[g])},
                               {"collective_all", spearman_json(p.collective_all[g])}};
    Json samples = Json::array();
    for (const auto& s : p.samples) {
      Json peak = Json::array(), coll = Json::array();
      for (const auto& r : s.effort.regions)
        peak.push_back(json_number(r.peak)), coll.push_back(json_number(r.collective));
      samples.push_back({{"scale", s.scale},
                         {"seed", s.seed},
                         {"peak", peak},
                         {"collective", coll},
                         {"weight", json_number(s.laban.weight)},
                         {"time", json_number(s.laban.time)},
                         {"flow", json_number(s.laban.flow)}});
    }
    per_prompt.push_back(
        {{"prompt", p.prompt.text},
         {"category", p.prompt.category},
         {"regions", regions},
         {"laban",
          {{"weight", spearman_json(p.weight)}, {"time", spearman_json(p.time)}, {"flow", spearman_json(p.flow)}}},
         {"samples", samples}});
  }
  return {{"structural",
           {{"peak_pct", json_number(peak_pct)},
            {"collective_pct", json_number(collective_pct)},
            {"peak_pct_all", json_number(peak_pct_all)},
            {"collective_pct_all", json_number(collective_pct_all)}}},
          {"laban",
           {{"weight_pct", json_number(weight_pct)},
            {"time_pct", json_number(time_pct)},
            {"flow_pct", json_number(flow_pct)}}},
          {"per_prompt", per_prompt}};
}

namespace {
using Cells = std::vector<std::vector<std::string>>;
EFFORT_PROTOCOL((ProtocolInfo{
    "consistency",
    true,
    {"prompts"},
    {ReportColumns{"control",
                   20,
                   {"struct. peak %", "struct. coll. %", "Weight %", "Flow %", "Time %"},
                   [](const Json& c) {
                     return Cells{{report_number(c, {"structural", "peak_pct"}, 1),
                                   report_number(c, {"structural", "collective_pct"}, 1),
                                   report_number(c, {"laban", "weight_pct"}, 1),
                                   report_number(c, {"laban", "flow_pct"}, 1),
                                   report_number(c, {"laban", "time_pct"}, 1)}};
                   }},
     ReportColumns{"selectivity", 10, {"all-sample peak %", "all-sample coll. %"}, [](const Json& c) {
                     return Cells{{report_number(c, {"structural", "peak_pct_all"}, 1),
                                   report_number(c, {"structural", "collective_pct_all"}, 1)}};
                   }}}}));
}  // namespace

}  // namespace effort
