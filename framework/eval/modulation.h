#pragma once
// Body-part modulation (paper IV-C): the scenarios of Fig. 4 as requests, and pass criteria on
// the measured effort per region, averaged over seeds.
//   prompt 1 "a person waves both hands": S0 typical effort; S1 every region held still (0)
//     but the left upper one (typical); S2 the same with the left upper region at an atypical
//     pair, high peak and low collective (1.3x and 0.6x typical: the paper's (0.3, 1.0) are
//     HumanML3D's values, outside this data's range).
//   prompt 2 "a person waves their hands": S0 typical; S3A only the right upper region
//     (typical), S3B only the left upper one, S30 both upper regions (mirrored, typical), the
//     other regions still.
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/motion/effort_metrics.h"

namespace effort {

/// One scenario: a prompt and a relative (peak, collective) per region (1 = typical).
struct Scenario {
  std::string name, prompt, reference;  // reference: the scenario its criteria compare with
  std::vector<std::pair<double, double>> relative;
  std::string criterion;  // stated in the output
};

/// The six scenarios (two S0s) for `regions` (the run's region names).
std::vector<Scenario> modulation_scenarios(const std::vector<std::string>& regions);

struct ScenarioResult {
  Scenario scenario;
  std::vector<EffortTable> samples;      // one per seed
  std::vector<double> peak, collective;  // seed means per region
  bool judged = false, passed = false;
  std::string detail;  // the numbers behind the verdict
};

struct Modulation {
  std::vector<std::string> regions;
  std::vector<ScenarioResult> scenarios;
  int passed() const;
  int judged() const;
  Json to_json() const;
  std::string to_text() const;
};

/// Seed means and verdicts; `samples[k]` holds scenario k's measured tables.
Modulation judge_modulation(const std::vector<Scenario>& scenarios,
                            const std::vector<std::vector<EffortTable>>& samples,
                            const std::vector<double>& typical_peak);

}  // namespace effort
