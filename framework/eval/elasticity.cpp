#include "framework/eval/elasticity.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"

namespace effort {

double fixed_effects_slope(const std::vector<double>& x, const std::vector<double>& y, const std::vector<int>& group) {
  if (x.size() != y.size() || x.size() != group.size())
    throw Error(ErrorCode::kInvalidArgument, "elasticity", "x, y and groups differ in length");
  std::map<int, std::pair<double, double>> sums;  // group -> (sum x, sum y)
  std::map<int, int> counts;
  for (size_t i = 0; i < x.size(); ++i) {
    sums[group[i]].first += x[i];
    sums[group[i]].second += y[i];
    ++counts[group[i]];
  }
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const auto& s = sums[group[i]];
    const double n = counts[group[i]];
    const double dx = x[i] - s.first / n, dy = y[i] - s.second / n;
    sxy += dx * dy;
    sxx += dx * dx;
  }
  return sxx > 0 ? sxy / sxx : 0.0;
}

double slope_permutation_p(const std::vector<double>& x, const std::vector<double>& y, const std::vector<int>& group,
                           int permutations, uint64_t seed) {
  const double observed = std::fabs(fixed_effects_slope(x, y, group));
  std::map<int, std::vector<size_t>> rows;
  for (size_t i = 0; i < group.size(); ++i) rows[group[i]].push_back(i);
  std::mt19937_64 rng(seed);
  std::vector<double> shuffled = x;
  int extreme = 0;
  for (int k = 0; k < permutations; ++k) {
    for (const auto& [g, idx] : rows) {
      std::vector<double> xs;
      for (size_t i : idx) xs.push_back(x[i]);
      std::shuffle(xs.begin(), xs.end(), rng);
      for (size_t m = 0; m < idx.size(); ++m) shuffled[idx[m]] = xs[m];
    }
    // A relative tolerance, so that a permutation equal to the observed order counts as extreme.
    if (std::fabs(fixed_effects_slope(shuffled, y, group)) >= observed * (1 - 1e-12)) ++extreme;
  }
  return (1.0 + extreme) / (1.0 + permutations);
}

namespace {

double log_effort(double v) { return std::log(std::max(v, 1e-9)); }

/// Slopes per region of the samples whose seed is in `seeds` (a seed drawn twice is two groups).
void slopes_of(const std::vector<EvalSample>& samples, const std::vector<int>& seeds, std::vector<double>& peak,
               std::vector<double>& coll) {
  const size_t n = samples.empty() ? 0 : samples[0].effort.regions.size();
  std::vector<double> x;
  std::vector<std::vector<double>> yp(n), yc(n);
  std::vector<int> group;
  for (size_t c = 0; c < seeds.size(); ++c)
    for (const auto& s : samples) {
      if (s.seed != seeds[c] || s.effort.regions.size() != n || !(s.scale > 0)) continue;
      x.push_back(std::log(s.scale));
      group.push_back(static_cast<int>(c));
      for (size_t g = 0; g < n; ++g) {
        yp[g].push_back(log_effort(s.effort.regions[g].peak));
        yc[g].push_back(log_effort(s.effort.regions[g].collective));
      }
    }
  peak.assign(n, 0.0);
  coll.assign(n, 0.0);
  for (size_t g = 0; g < n; ++g) {
    peak[g] = fixed_effects_slope(x, yp[g], group);
    coll[g] = fixed_effects_slope(x, yc[g], group);
  }
}

std::vector<int> seeds_of(const std::vector<EvalSample>& samples) {
  std::set<int> s;
  for (const auto& x : samples) s.insert(x.seed);
  return {s.begin(), s.end()};
}

/// Target and others' mean slopes, summed over targets (to be divided by the count).
struct Sums {
  double tp = 0, tc = 0, op = 0, oc = 0;
  int n = 0;
  void add(size_t target, const std::vector<double>& peak, const std::vector<double>& coll) {
    if (target >= peak.size()) return;
    tp += peak[target];
    tc += coll[target];
    double sp = 0, sc = 0;
    int others = 0;
    for (size_t g = 0; g < peak.size(); ++g)
      if (g != target) sp += std::fabs(peak[g]), sc += std::fabs(coll[g]), ++others;
    if (others) op += sp / others, oc += sc / others;
    ++n;
  }
};

double ratio(double a, double b) { return b != 0 ? a / b : 0.0; }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

Json estimate_json(const Estimate& e) {
  return {{"value", json_number(e.value)}, {"lo", json_number(e.lo)}, {"hi", json_number(e.hi)}};
}

}  // namespace

TargetElasticity target_elasticity(size_t target_index, const std::vector<EvalSample>& samples, int permutations,
                                   uint64_t seed) {
  TargetElasticity t;
  t.target_index = target_index;
  slopes_of(samples, seeds_of(samples), t.peak, t.collective);
  const size_t n = t.peak.size();
  std::vector<double> x;
  std::vector<int> group;
  for (const auto& s : samples)
    if (s.effort.regions.size() == n && s.scale > 0) x.push_back(std::log(s.scale)), group.push_back(s.seed);
  for (size_t g = 0; g < n; ++g) {
    std::vector<double> yp, yc;
    for (const auto& s : samples)
      if (s.effort.regions.size() == n && s.scale > 0)
        yp.push_back(log_effort(s.effort.regions[g].peak)), yc.push_back(log_effort(s.effort.regions[g].collective));
    t.peak_p.push_back(slope_permutation_p(x, yp, group, permutations, seed + 2 * g));
    t.collective_p.push_back(slope_permutation_p(x, yc, group, permutations, seed + 2 * g + 1));
  }
  return t;
}

ElasticitySummary summarise_elasticity(const std::vector<ElasticityInput>& targets,
                                       std::vector<TargetElasticity>* per_target, int bootstrap, int permutations,
                                       uint64_t seed) {
  ElasticitySummary s;
  s.bootstrap = bootstrap;
  std::vector<TargetElasticity> all;
  Sums sums;
  int sig[4] = {0, 0, 0, 0}, others = 0;
  for (size_t k = 0; k < targets.size(); ++k) {
    if (!targets[k].samples) throw Error(ErrorCode::kInternal, "elasticity", "a target without samples");
    all.push_back(target_elasticity(targets[k].target_index, *targets[k].samples, permutations, seed + 1000 * k));
    const TargetElasticity& t = all.back();
    if (t.target_index >= t.peak.size()) continue;
    sums.add(t.target_index, t.peak, t.collective);
    sig[0] += t.peak_p[t.target_index] < 0.05;
    sig[1] += t.collective_p[t.target_index] < 0.05;
    for (size_t g = 0; g < t.peak.size(); ++g)
      if (g != t.target_index) sig[2] += t.peak_p[g] < 0.05, sig[3] += t.collective_p[g] < 0.05, ++others;
  }
  if (sums.n) {
    s.target_peak.value = sums.tp / sums.n;
    s.target_collective.value = sums.tc / sums.n;
    s.others_peak.value = sums.op / sums.n;
    s.others_collective.value = sums.oc / sums.n;
    s.leak_peak.value = ratio(s.others_peak.value, s.target_peak.value);
    s.leak_collective.value = ratio(s.others_collective.value, s.target_collective.value);
    s.target_significant_peak_pct = 100.0 * sig[0] / sums.n;
    s.target_significant_collective_pct = 100.0 * sig[1] / sums.n;
    if (others)
      s.others_significant_peak_pct = 100.0 * sig[2] / others,
      s.others_significant_collective_pct = 100.0 * sig[3] / others;
  }
  // The bootstrap resamples prompts and seeds, the two sources of the protocol's variation.
  std::vector<std::string> prompts;
  std::map<std::string, std::vector<size_t>> by_prompt;
  std::set<int> seed_set;
  for (size_t k = 0; k < targets.size(); ++k) {
    if (!by_prompt.count(targets[k].prompt)) prompts.push_back(targets[k].prompt);
    by_prompt[targets[k].prompt].push_back(k);
    for (const auto& x : *targets[k].samples) seed_set.insert(x.seed);
  }
  const std::vector<int> seeds(seed_set.begin(), seed_set.end());
  std::mt19937_64 rng(seed);
  std::vector<double> draws[6];
  for (int b = 0; b < bootstrap && !prompts.empty() && !seeds.empty(); ++b) {
    std::vector<int> drawn_seeds;
    for (size_t i = 0; i < seeds.size(); ++i) drawn_seeds.push_back(seeds[rng() % seeds.size()]);
    Sums r;
    for (size_t i = 0; i < prompts.size(); ++i)
      for (size_t k : by_prompt[prompts[rng() % prompts.size()]]) {
        std::vector<double> peak, coll;
        slopes_of(*targets[k].samples, drawn_seeds, peak, coll);
        r.add(targets[k].target_index, peak, coll);
      }
    if (!r.n) continue;
    const double tp = r.tp / r.n, tc = r.tc / r.n, op = r.op / r.n, oc = r.oc / r.n;
    double v[6] = {tp, tc, op, oc, ratio(op, tp), ratio(oc, tc)};
    for (int k = 0; k < 6; ++k) draws[k].push_back(v[k]);
  }
  Estimate* out[6] = {&s.target_peak,       &s.target_collective, &s.others_peak,
                      &s.others_collective, &s.leak_peak,         &s.leak_collective};
  for (int k = 0; k < 6; ++k) {
    out[k]->lo = draws[k].empty() ? out[k]->value : percentile(draws[k], 0.025);
    out[k]->hi = draws[k].empty() ? out[k]->value : percentile(draws[k], 0.975);
  }
  if (per_target) *per_target = std::move(all);
  return s;
}

Json ElasticitySummary::to_json() const {
  return {{"target_peak", estimate_json(target_peak)},
          {"target_collective", estimate_json(target_collective)},
          {"others_peak", estimate_json(others_peak)},
          {"others_collective", estimate_json(others_collective)},
          {"leakage_peak", estimate_json(leak_peak)},
          {"leakage_collective", estimate_json(leak_collective)},
          {"target_significant_peak_pct", json_number(target_significant_peak_pct)},
          {"target_significant_collective_pct", json_number(target_significant_collective_pct)},
          {"others_significant_peak_pct", json_number(others_significant_peak_pct)},
          {"others_significant_collective_pct", json_number(others_significant_collective_pct)},
          {"bootstrap", bootstrap}};
}

}  // namespace effort
