// Selectivity, effort MAE, modulation verdicts and the sweep report, on synthetic measurements
// whose answers are worked out by hand.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/eval/effort_mae.h"
#include "framework/eval/modulation.h"
#include "framework/eval/protocol_registry.h"
#include "framework/eval/report.h"
#include "framework/eval/selectivity.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const std::vector<std::string> kRegions = {"root",       "left_lower",  "right_lower", "spine",
                                           "left_upper", "right_upper", "head"};

EffortTable table(const std::vector<double>& peak, const std::vector<double>& coll) {
  EffortTable t;
  for (size_t g = 0; g < peak.size(); ++g) t.regions.push_back({kRegions[g], peak[g], coll[g]});
  return t;
}

TEST(Selectivity, TargetRhoAndLeakage) {
  // Target region 1 follows its scale; region 0 follows it too (leaks, rho 1); region 2 falls
  // (|rho| 1 leaks as much); region 3 does not move at all (undefined: no leakage).
  std::vector<EvalSample> samples;
  for (double s : {0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3})
    samples.push_back({s, 0, table({0.5 * s, s, 1 / s, 0.2}, {s, s, 1, 0.2}), {}});
  SelectivityTarget t = selectivity_target({"a person kicks", "lower"}, 1, samples);
  EXPECT_EQ(t.target, "left_lower");
  EXPECT_DOUBLE_EQ(t.by_region.peak[1].rho, 1.0);
  EXPECT_TRUE(controlled(t.by_region.peak[1]));
  EXPECT_NEAR(t.leak_peak, (1.0 + 1.0 + 0.0) / 3, 1e-12);
  // Collective: region 0 rises (1), regions 2 and 3 are constant (0).
  EXPECT_NEAR(t.leak_collective, 1.0 / 3, 1e-12);
  Selectivity s = summarise_selectivity({t, selectivity_target({"a person kicks", "lower"}, 3, samples)});
  // Second target (region 3) is constant: rho 0, not controlled.
  EXPECT_NEAR(s.target_peak_rho, 0.5, 1e-12);
  EXPECT_NEAR(s.controlled_peak_pct, 50, 1e-12);
  YAML::Node j = YAML::Load(dump_json(s.to_json()));
  EXPECT_EQ(j["per_target"].size(), 2u);
  EXPECT_NEAR(j["summary"]["leakage_peak"].as<double>(), s.leak_peak, 1e-9);
  // 7 scales: what a region that ignores the scale scores on average (see spearman_test).
  EXPECT_NEAR(j["summary"]["leakage_noise_floor"].as<double>(), 1694.0 / 5040, 1e-9);
  EXPECT_EQ(j["per_target"][0]["target"].as<std::string>(), "left_lower");
  EXPECT_THROW(selectivity_target({"x", "y"}, 9, samples), Error);
}

TEST(Selectivity, UncarriedLeakageLeavesOutTheRegionsRidingOnTheTarget) {
  // As above: region 0 rises with the target (|rho| 1), region 2 falls (1), region 3 is constant
  // (0). With region 0 riding on the target, only regions 2 and 3 count: (1 + 0) / 2.
  std::vector<EvalSample> samples;
  for (double s : {0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3})
    samples.push_back({s, 0, table({0.5 * s, s, 1 / s, 0.2}, {s, s, 1, 0.2}), {}});
  SelectivityTarget t = selectivity_target({"a person kicks", "lower"}, 1, samples, {true, false, false, false});
  EXPECT_EQ(t.free_regions, 2);
  EXPECT_NEAR(t.uncarried_peak, 0.5, 1e-12);
  EXPECT_NEAR(t.uncarried_collective, 0.0, 1e-12);
  EXPECT_NEAR(t.leak_peak, 2.0 / 3, 1e-12);  // the plain leakage still counts every other region
  // In size, at 1.3 against 0.7: region 0 x1.857 (|g - 1| 0.857), region 2 x0.538 (0.462), region 3 x1 (0).
  EXPECT_NEAR(t.others_change_peak, (1.3 / 0.7 - 1 + 1 - 0.7 / 1.3 + 0) / 3, 1e-12);
  EXPECT_NEAR(t.uncarried_change_peak, (1 - 0.7 / 1.3 + 0) / 2, 1e-12);
  // A target everything rides on has no free region and is left out of the summary's mean.
  SelectivityTarget all = selectivity_target({"a person kicks", "lower"}, 1, samples, {true, false, true, true});
  EXPECT_EQ(all.free_regions, 0);
  Selectivity s = summarise_selectivity({t, all});
  EXPECT_NEAR(s.uncarried_peak, 0.5, 1e-12);
  YAML::Node j = YAML::Load(dump_json(s.to_json()));
  EXPECT_NEAR(j["summary"]["leakage_uncarried_peak"].as<double>(), 0.5, 1e-9);
  EXPECT_EQ(j["per_target"][1]["free_regions"].as<int>(), 0);
}

TEST(Selectivity, GainIsTheSeedMeanAtTheLargestScaleOverTheSmallest) {
  // Two seeds per scale; the target (region 1) has peak 0.02 / 0.04 at 0.7 (mean 0.03) and
  // 0.05 / 0.07 at 1.3 (mean 0.06): gain 2.0 against the asked 1.3 / 0.7. Collective: 1 and 1.5.
  std::vector<EvalSample> samples;
  for (int seed = 0; seed < 2; ++seed) {
    samples.push_back({0.7, seed, table({1, seed ? 0.04 : 0.02, 1}, {1, 1, 1}), {}});
    samples.push_back({1.0, seed, table({1, 0.9, 1}, {1, 9, 1}), {}});
    samples.push_back({1.3, seed, table({1, seed ? 0.07 : 0.05, 1}, {1, 1.5, 1}), {}});
  }
  SelectivityTarget t = selectivity_target({"a person kicks", "lower"}, 1, samples);
  EXPECT_NEAR(t.gain_peak, 2.0, 1e-12);
  EXPECT_NEAR(t.gain_collective, 1.5, 1e-12);
  EXPECT_NEAR(t.requested_gain, 1.3 / 0.7, 1e-12);
  // The other regions: region 0 unchanged (gain 1), region 2 collective 1 -> 1 but peak steady.
  ASSERT_EQ(t.region_gain_peak.size(), 3u);
  EXPECT_NEAR(t.region_gain_peak[0], 1.0, 1e-12);
  EXPECT_NEAR(t.others_change_peak, 0.0, 1e-12);
  // A target that never moved at the smallest scale has no gain (0), and the mean counts it.
  SelectivityTarget still =
      selectivity_target({"a person kicks", "lower"}, 1,
                         {{0.7, 0, table({1, 0, 1}, {1, 0, 1}), {}}, {1.3, 0, table({1, 0.1, 1}, {1, 1, 1}), {}}});
  EXPECT_EQ(still.gain_peak, 0);
  Selectivity s = summarise_selectivity({t, still});
  EXPECT_NEAR(s.gain_peak, 1.0, 1e-12);
  EXPECT_NEAR(s.requested_gain, 1.3 / 0.7, 1e-12);
  YAML::Node j = YAML::Load(dump_json(s.to_json()));
  EXPECT_NEAR(j["summary"]["gain_peak"].as<double>(), 1.0, 1e-9);
  EXPECT_NEAR(j["per_target"][0]["gain_collective"].as<double>(), 1.5, 1e-9);
}

TEST(EffortMae, HandComputedErrors) {
  std::vector<EffortTable> truth = {table({0.1, 0.2}, {1, 2}), table({0.3, 0.1}, {3, 1})};
  std::vector<EffortTable> asked = {table({0.12, 0.2}, {1.5, 2}), table({0.3, 0.05}, {2, 1})};
  std::vector<EffortTable> typical = {table({0.2, 0.2}, {2, 2}), table({0.2, 0.2}, {2, 2})};
  EffortMae m = effort_mae(truth, asked, typical);
  EXPECT_EQ(m.clips, 2);
  EXPECT_NEAR(m.requested.peak[0], 0.01, 1e-12);
  EXPECT_NEAR(m.requested.peak[1], 0.025, 1e-12);
  EXPECT_NEAR(m.requested.peak_mean, 0.0175, 1e-12);
  EXPECT_NEAR(m.requested.collective[0], 0.75, 1e-12);
  EXPECT_NEAR(m.requested.collective_mean, 0.375, 1e-12);
  EXPECT_NEAR(m.typical.peak[0], 0.1, 1e-12);
  EXPECT_NEAR(m.typical.collective_mean, (1 + 1 + 0 + 1) / 4.0, 1e-12);
  YAML::Node j = YAML::Load(dump_json(m.to_json()));
  EXPECT_NEAR(j["requested"]["peak"].as<double>(), 0.0175, 1e-9);
  EXPECT_NEAR(j["typical"]["per_region"]["root"]["peak"].as<double>(), 0.1, 1e-9);
  m.clips_plausibility.foot_skate = 0.002;
  m.requested_plausibility.foot_skate = 0.004;
  j = YAML::Load(dump_json(m.to_json()));
  EXPECT_NEAR(j["foot_skate"]["clips"].as<double>(), 0.002, 1e-12);
  EXPECT_NEAR(j["foot_skate"]["requested"].as<double>(), 0.004, 1e-12);
  EXPECT_EQ(j["foot_skate"]["typical"].as<double>(), 0.0);
  EXPECT_NEAR(j["plausibility"]["requested"]["foot_skate"].as<double>(), 0.004, 1e-12);
  EXPECT_EQ(j["plausibility"]["clips"]["jerk"].as<double>(), 0.0);
  // Unpaired or mislabelled tables are an error, not a silent answer.
  EXPECT_THROW(effort_mae(truth, {asked[0]}, typical), Error);
  std::vector<EffortTable> renamed = asked;
  renamed[1].regions[0].name = "head";
  EXPECT_THROW(effort_mae(truth, renamed, typical), Error);
}

TEST(Modulation, VerdictsFollowTheStatedCriteria) {
  auto scenarios = modulation_scenarios(kRegions);
  ASSERT_EQ(scenarios.size(), 7u);
  EXPECT_EQ(scenarios[1].name, "S1");
  EXPECT_EQ(scenarios[1].relative[4], (std::pair<double, double>{1, 1}));  // left upper kept
  EXPECT_EQ(scenarios[1].relative[0], (std::pair<double, double>{0, 0}));
  EXPECT_EQ(scenarios[2].relative[4], (std::pair<double, double>{1.3, 0.6}));
  const std::vector<double> typical(7, 0.1);
  auto peaks = [](std::vector<double> p) { return std::vector<EffortTable>{table(p, std::vector<double>(7, 1))}; };
  std::vector<std::vector<EffortTable>> good = {
      peaks({0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1}),         // S0: both arms at typical
      peaks({0.01, 0.01, 0.01, 0.01, 0.08, 0.01, 0.01}),  // S1: others < 1/4, left keeps 80 %
      peaks({0.01, 0.01, 0.01, 0.01, 0.12, 0.01, 0.01}),  // S2: left above S1
      peaks({0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1}),         // S0'
      peaks({0.01, 0.01, 0.01, 0.01, 0.02, 0.1, 0.01}),   // S3A: right 5x left
      peaks({0.01, 0.01, 0.01, 0.01, 0.1, 0.04, 0.01}),   // S3B: left 2.5x right
      peaks({0.01, 0.01, 0.01, 0.01, 0.09, 0.1, 0.01}),   // S30: symmetric
  };
  Modulation m = judge_modulation(scenarios, good, typical);
  EXPECT_EQ(m.judged(), 6);
  EXPECT_EQ(m.passed(), 6) << m.to_text();
  // Each criterion can fail on its own.
  auto bad = good;
  bad[1] = peaks({0.03, 0.01, 0.01, 0.01, 0.08, 0.01, 0.01});  // root at 0.3x S0
  bad[4] = peaks({0.01, 0.01, 0.01, 0.01, 0.06, 0.1, 0.01});   // right only 1.67x left
  bad[6] = peaks({0.01, 0.01, 0.01, 0.01, 0.04, 0.1, 0.01});   // asymmetric
  Modulation b = judge_modulation(scenarios, bad, typical);
  EXPECT_FALSE(b.scenarios[1].passed);
  EXPECT_TRUE(b.scenarios[2].passed);  // S2 is judged against S1's left upper (0.08), not on S1's verdict
  EXPECT_FALSE(b.scenarios[4].passed);
  EXPECT_FALSE(b.scenarios[6].passed);
  EXPECT_TRUE(b.scenarios[5].passed);
  // S0 fails when an arm hardly moves; a region still in the reference must stay still (no
  // division by its zero); an arm that "outpaces" a frozen one must still move itself.
  auto edge = good;
  edge[0] = peaks({0.1, 0.1, 0.1, 0.1, 0.04, 0.1, 0.1});
  edge[3] = peaks({0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.0});         // S0': head still
  edge[4] = peaks({0.01, 0.01, 0.01, 0.01, 0.001, 0.02, 0.0});  // S3A: right arm at 0.2x typical
  edge[5] = peaks({0.01, 0.01, 0.01, 0.01, 0.1, 0.04, 0.01});   // S3B: head moves where S0' had it still
  Modulation e = judge_modulation(scenarios, edge, typical);
  EXPECT_FALSE(e.scenarios[0].passed);
  EXPECT_TRUE(e.scenarios[1].passed);
  EXPECT_FALSE(e.scenarios[4].passed);
  EXPECT_FALSE(e.scenarios[5].passed);
  YAML::Node j = YAML::Load(dump_json(b.to_json()));
  EXPECT_EQ(j["scenarios"].size(), 7u);
  EXPECT_FALSE(j["scenarios"][3]["judged"].as<bool>());
  EXPECT_FALSE(j["scenarios"][1]["criterion"].as<std::string>().empty());
}

TEST(SweepReport, TabulatesEveryPointAndNamesBadFiles) {
  test::TempDir d;
  EXPECT_THROW(sweep_report_markdown(d.path()), Error);  // no sweep.json
  test::write_text(
      d / "sweep.json",
      "{\"sweep\":\"s\",\"points\":[{\"name\":\"a\",\"overrides\":\"x=1\",\"status\":\"finished\",\"best_val\":0.25},"
      "{\"name\":\"b\",\"overrides\":\"x=2\",\"status\":\"failed\",\"best_val\":-1}]}");
  std::filesystem::create_directories(d / "a/eval");
  test::write_text(
      d / "a/eval/consistency.json",
      "{\"structural\":{\"peak_pct\":74.5,\"collective_pct\":60.2,\"peak_pct_all\":50,\"collective_pct_all\":40},"
      "\"laban\":{\"weight_pct\":78.6,\"time_pct\":92.9,\"flow_pct\":85.7},\"per_prompt\":[]}");
  test::write_text(
      d / "a/eval/effort-mae.json",
      "{\"requested\":{\"peak\":0.0597,\"collective\":1.574},\"typical\":{\"peak\":0.08,\"collective\":2.5}}");
  std::string md = sweep_report_markdown(d.path());
  EXPECT_NE(md.find("| a | 0.2500 | 0.0597 (0.0800) | 1.574 (2.500) | 74.5 | 60.2 | 78.6 | 85.7 | 92.9 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| b | - | - | - | - | - | - | - | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("FID"), std::string::npos);
  YAML::Node j = YAML::Load(sweep_report_json(d.path()));
  EXPECT_NEAR(j["points"][0]["evals"]["consistency"]["structural"]["peak_pct"].as<double>(), 74.5, 1e-9);
  EXPECT_TRUE(j["points"][1]["evals"].size() == 0);
  test::write_text(d / "a/eval/selectivity.json", "{\"summary\": [unclosed");
  try {
    sweep_report_markdown(d.path());
    FAIL() << "a malformed evaluation file must be an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("selectivity.json"), std::string::npos) << e.what();
  }
}

TEST(ProtocolRegistry, NamesFlagsAndReportColumns) {
  std::set<std::string> registered;
  for (const ProtocolInfo* p : protocols::all()) registered.insert(p->name);
  EXPECT_EQ(registered, (std::set<std::string>{"calibrate", "consistency", "edit", "effort-mae", "modulation",
                                               "selectivity", "selectivity-reference", "standard"}));
  EXPECT_FALSE(protocols::get("selectivity-reference", "t").per_run);
  EXPECT_TRUE(protocols::get("standard", "t").sweep_flags.count("evaluator"));
  const std::string why = test::error_of([] { protocols::get("selectivty", "--eval"); });
  EXPECT_NE(why.find("--eval: 'selectivty' is not an evaluation protocol, did you mean 'selectivity'?"),
            std::string::npos)
      << why;
  // Every protocol that runs per point has columns in the report.
  for (const ProtocolInfo* p : protocols::all()) EXPECT_EQ(p->per_run, !p->report.empty()) << p->name;
}

}  // namespace
}  // namespace effort
