#include "framework/eval/modulation.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_registry.h"

namespace effort {
namespace {

size_t index_of(const std::vector<std::string>& regions, const std::string& name) {
  auto it = std::find(regions.begin(), regions.end(), name);
  if (it == regions.end())
    throw Error(ErrorCode::kInvalidArgument, "modulation", "the run has no region '" + name + "'");
  return static_cast<size_t>(it - regions.begin());
}

const char* const kBoth = "a person waves both hands";
const char* const kEither = "a person waves their hands";

}  // namespace

std::vector<Scenario> modulation_scenarios(const std::vector<std::string>& regions) {
  const size_t n = regions.size(), left = index_of(regions, "left_upper"), right = index_of(regions, "right_upper");
  auto only = [&](std::vector<size_t> kept, std::pair<double, double> value) {
    std::vector<std::pair<double, double>> rel(n, {0.0, 0.0});
    for (size_t k : kept) rel[k] = value;
    return rel;
  };
  std::vector<std::pair<double, double>> typical(n, {1.0, 1.0});
  return {
      {"S0", kBoth, "", typical, "both arms move: left and right upper peak at least half their typical value"},
      {"S1", kBoth, "S0", only({left}, {1, 1}),
       "suppression: every other region's peak below a quarter of its S0 value, left upper keeps at least half of its "
       "S0 peak"},
      {"S2", kBoth, "S0", only({left}, {1.3, 0.6}),
       "suppression-amplification: every other region's peak below a quarter of its S0 value, left upper peak above "
       "its S1 value"},
      {"S0'", kEither, "", typical, "reference for S3A, S3B and S30 (the prompt leaves the arm open): no criterion"},
      {"S3A", kEither, "S0'", only({right}, {1, 1}),
       "right arm only: right upper peak at least twice the left upper one and at least half its typical value; the "
       "regions other than the arms below a quarter of S0'"},
      {"S3B", kEither, "S0'", only({left}, {1, 1}),
       "left arm only: left upper peak at least twice the right upper one and at least half its typical value; the "
       "regions other than the arms below a quarter of S0'"},
      {"S30", kEither, "S0'", only({left, right}, {1, 1}),
       "both arms: the smaller upper peak at least half the larger, each at least half its typical value; other "
       "regions below a quarter of S0'"},
  };
}

int Modulation::passed() const {
  int n = 0;
  for (const auto& s : scenarios) n += s.judged && s.passed;
  return n;
}

int Modulation::judged() const {
  int n = 0;
  for (const auto& s : scenarios) n += s.judged;
  return n;
}

Modulation judge_modulation(const std::vector<Scenario>& scenarios,
                            const std::vector<std::vector<EffortTable>>& samples,
                            const std::vector<double>& typical_peak) {
  if (samples.size() != scenarios.size())
    throw Error(ErrorCode::kInvalidArgument, "modulation", "one list of samples per scenario");
  Modulation m;
  for (size_t k = 0; k < scenarios.size(); ++k) {
    ScenarioResult r;
    r.scenario = scenarios[k];
    r.samples = samples[k];
    if (r.samples.empty())
      throw Error(ErrorCode::kInvalidArgument, "modulation", "scenario " + r.scenario.name + " has no samples");
    const size_t g = r.samples[0].regions.size();
    if (m.regions.empty())
      for (const auto& reg : r.samples[0].regions) m.regions.push_back(reg.name);
    r.peak.assign(g, 0);
    r.collective.assign(g, 0);
    for (const auto& t : r.samples)
      for (size_t i = 0; i < g; ++i) {
        r.peak[i] += t.regions.at(i).peak / static_cast<double>(r.samples.size());
        r.collective[i] += t.regions.at(i).collective / static_cast<double>(r.samples.size());
      }
    m.scenarios.push_back(std::move(r));
  }
  auto find = [&](const std::string& name) -> const ScenarioResult& {
    for (const auto& s : m.scenarios)
      if (s.scenario.name == name) return s;
    throw Error(ErrorCode::kInvalidArgument, "modulation", "no scenario " + name);
  };
  const size_t left = index_of(m.regions, "left_upper"), right = index_of(m.regions, "right_upper");
  for (auto& r : m.scenarios) {
    const std::string& name = r.scenario.name;
    std::ostringstream d;
    auto still_except = [&](std::vector<size_t> kept) {
      const ScenarioResult& ref = find(r.scenario.reference);
      bool ok = true;
      double worst = 0;
      std::string worst_region;
      for (size_t i = 0; i < m.regions.size(); ++i) {
        if (std::find(kept.begin(), kept.end(), i) != kept.end()) continue;
        // Compared without dividing: a region still in the reference must stay still here.
        ok = ok && r.peak[i] < 0.25 * ref.peak[i];
        double ratio = ref.peak[i] > 0 ? r.peak[i] / ref.peak[i] : (r.peak[i] > 0 ? 1e9 : 0);
        if (ratio >= worst) worst = ratio, worst_region = m.regions[i];
      }
      d << "largest other-region peak " << fixed(worst, 3) << "x " << r.scenario.reference << " (" << worst_region
        << "); ";
      return ok;
    };
    r.judged = true;
    if (name == "S0") {
      double lr = r.peak[left] / typical_peak.at(left), rr = r.peak[right] / typical_peak.at(right);
      d << "left upper " << fixed(lr, 3) << "x typical, right upper " << fixed(rr, 3) << "x typical";
      r.passed = lr >= 0.5 && rr >= 0.5;
    } else if (name == "S1") {
      bool still = still_except({left});
      double keep = r.peak[left] / find("S0").peak[left];
      d << "left upper " << fixed(keep, 3) << "x S0";
      r.passed = still && keep >= 0.5;
    } else if (name == "S2") {
      bool still = still_except({left});
      double amp = r.peak[left] / find("S1").peak[left];
      d << "left upper " << fixed(amp, 3) << "x S1";
      r.passed = still && amp > 1;
    } else if (name == "S3A" || name == "S3B") {
      bool still = still_except({left, right});
      size_t mover = name == "S3A" ? right : left, other = name == "S3A" ? left : right;
      // The asked-for arm must move, not only outpace a frozen one.
      double moved = r.peak[mover] / typical_peak.at(mover);
      bool ratio_ok = r.peak[mover] >= 2 * r.peak[other];
      d << m.regions[mover] << " / " << m.regions[other] << " peak "
        << (r.peak[other] > 0 ? fixed(r.peak[mover] / r.peak[other], 3) : "inf") << ", " << m.regions[mover] << " "
        << fixed(moved, 3) << "x typical";
      r.passed = still && ratio_ok && moved >= 0.5;
    } else if (name == "S30") {
      bool still = still_except({left, right});
      double lo = std::min(r.peak[left], r.peak[right]), hi = std::max(r.peak[left], r.peak[right]);
      double lr = r.peak[left] / typical_peak.at(left), rr = r.peak[right] / typical_peak.at(right);
      d << "smaller / larger arm peak " << fixed(hi > 0 ? lo / hi : 0, 3) << ", left " << fixed(lr, 3)
        << "x typical, right " << fixed(rr, 3) << "x typical";
      r.passed = still && hi > 0 && lo / hi >= 0.5 && lr >= 0.5 && rr >= 0.5;
    } else {
      r.judged = false;
      d << "reference";
    }
    r.detail = d.str();
  }
  return m;
}

Json Modulation::to_json() const {
  Json out_scenarios = Json::array();
  for (const auto& s : scenarios) {
    Json requested = Json::array(), peak = Json::array(), coll = Json::array();
    for (const auto& [p, c] : s.scenario.relative) requested.push_back({json_number(p), json_number(c)});
    for (double v : s.peak) peak.push_back(json_number(v));
    for (double v : s.collective) coll.push_back(json_number(v));
    out_scenarios.push_back({{"name", s.scenario.name},
                             {"prompt", s.scenario.prompt},
                             {"criterion", s.scenario.criterion},
                             {"judged", s.judged},
                             {"passed", s.passed},
                             {"detail", s.detail},
                             {"requested", requested},
                             {"peak", peak},
                             {"collective", coll},
                             {"seeds", s.samples.size()}});
  }
  return {{"passed", passed()}, {"judged", judged()}, {"regions", regions}, {"scenarios", out_scenarios}};
}

std::string Modulation::to_text() const {
  std::ostringstream os;
  os << "measured peak per region (m/frame at 20 fps), mean over seeds\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-5s", "");
  os << buf;
  for (const auto& r : regions) {
    std::snprintf(buf, sizeof buf, " %11s", r.c_str());
    os << buf;
  }
  os << "  verdict\n";
  for (const auto& s : scenarios) {
    std::snprintf(buf, sizeof buf, "%-5s", s.scenario.name.c_str());
    os << buf;
    for (double p : s.peak) {
      std::snprintf(buf, sizeof buf, " %11.4f", p);
      os << buf;
    }
    os << "  " << (!s.judged ? "-" : s.passed ? "PASS" : "FAIL") << "\n";
  }
  os << "criteria and numbers:\n";
  for (const auto& s : scenarios)
    os << "  " << s.scenario.name << " (" << s.scenario.prompt << "): " << s.scenario.criterion << "\n      "
       << s.detail << "\n";
  os << passed() << " of " << judged() << " scenarios pass\n";
  return os.str();
}

namespace {
using Cells = std::vector<std::vector<std::string>>;
EFFORT_PROTOCOL((ProtocolInfo{
    "modulation", true, {}, {ReportColumns{"selectivity", 30, {"modulation"}, [](const Json& m) {
                                             std::string mod = "-";
                                             if (m.is_object() && m.contains("passed") &&
                                                 m["passed"].is_number_integer() && m.contains("judged") &&
                                                 m["judged"].is_number_integer())
                                               mod = std::to_string(m["passed"].get<long>()) + " of " +
                                                     std::to_string(m["judged"].get<long>()) + " pass";
                                             return Cells{{mod}};
                                           }}}}));
}  // namespace

}  // namespace effort
