// Elasticity (framework/eval/elasticity.h): the seed-fixed-effects slope against numpy's least
// squares with seed dummies (tests/eval/text_motion_reference.py), the permutation test, and the
// leakage of synthetic selectivity targets whose answer is known.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "framework/core/json.h"
#include "framework/eval/elasticity.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const std::vector<double> kScales = {0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3};

/// Samples of 7 regions over the scales and `seeds` seeds, region g's effort scale^slopes[g]
/// times a per-seed level, with a small deterministic jitter.
std::vector<EvalSample> samples(const std::vector<double>& slopes, int seeds, double jitter) {
  std::vector<EvalSample> out;
  for (int s = 0; s < seeds; ++s)
    for (size_t k = 0; k < kScales.size(); ++k) {
      EvalSample e;
      e.scale = kScales[k];
      e.seed = s;
      for (size_t g = 0; g < slopes.size(); ++g) {
        const double level = 0.05 * (1 + 0.3 * s + 0.1 * g),
                     wobble = 1 + jitter * std::sin(17.0 * k + 5.0 * g + 3.0 * s);
        e.effort.regions.push_back({"r" + std::to_string(g), level * std::pow(kScales[k], slopes[g]) * wobble,
                                    4 * level * std::pow(kScales[k], slopes[g]) * wobble});
      }
      out.push_back(e);
    }
  return out;
}

TEST(Elasticity, FixedEffectsSlopeByHandAndAgainstNumpy) {
  // y = seed level + 0.5 x exactly: the slope is 0.5 whatever the levels.
  std::vector<double> x, y;
  std::vector<int> g;
  for (int s = 0; s < 3; ++s)
    for (double sc : kScales) x.push_back(std::log(sc)), y.push_back(10.0 * s + 0.5 * std::log(sc)), g.push_back(s);
  EXPECT_NEAR(fixed_effects_slope(x, y, g), 0.5, 1e-12);
  // Without the fixed effects the levels would be read as slope: here they are not.
  EXPECT_EQ(fixed_effects_slope({1, 1}, {2, 3}, {0, 0}), 0.0);  // x does not vary
  EXPECT_THROW(fixed_effects_slope({1, 2}, {1}, {0, 0}), Error);

  std::string out;
  ASSERT_EQ(test::run_command(
                "/usr/bin/python3 " + std::string(EFFORT_SOURCE_DIR) + "/tests/eval/text_motion_reference.py", &out),
            0)
      << "python3-scipy is needed for the reference values (tools/setup.sh --test installs it)\n"
      << out;
  std::istringstream in(out);
  int cases = 0;
  for (std::string line; std::getline(in, line);) {
    YAML::Node n = YAML::Load(line);
    if (!n["slope"]) continue;
    EXPECT_NEAR(fixed_effects_slope(n["x"].as<std::vector<double>>(), n["y"].as<std::vector<double>>(),
                                    n["group"].as<std::vector<int>>()),
                n["slope"].as<double>(), 1e-10);
    ++cases;
  }
  EXPECT_EQ(cases, 3);
}

TEST(Elasticity, PermutationTestRejectsAFollowerAndKeepsNoise) {
  std::vector<double> x, follow, noise;
  std::vector<int> g;
  for (int s = 0; s < 3; ++s)
    for (size_t k = 0; k < kScales.size(); ++k) {
      x.push_back(std::log(kScales[k]));
      follow.push_back(std::log(kScales[k]) + 0.01 * std::sin(3.0 * k + s));
      noise.push_back(std::sin(11.0 * k + 7.0 * s));
      g.push_back(s);
    }
  // Only the observed order (and near copies) is as extreme: p = 1 / (1 + 999).
  EXPECT_NEAR(slope_permutation_p(x, follow, g, 999, 1), 1.0 / 1000, 1e-12);
  EXPECT_GT(slope_permutation_p(x, noise, g, 999, 1), 0.05);
}

TEST(Elasticity, LeakageOfKnownSlopes) {
  // Target 0 follows its scale exactly; the others ride along at 0.3.
  auto leaky = samples({1, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3}, 3, 0.0);
  std::vector<TargetElasticity> per;
  ElasticitySummary s = summarise_elasticity({{"walk", 0, &leaky}}, &per, 200, 99, 1);
  ASSERT_EQ(per.size(), 1u);
  EXPECT_NEAR(per[0].peak[0], 1.0, 1e-12);
  EXPECT_NEAR(per[0].collective[3], 0.3, 1e-12);
  EXPECT_NEAR(s.target_peak.value, 1.0, 1e-12);
  EXPECT_NEAR(s.others_peak.value, 0.3, 1e-12);
  EXPECT_NEAR(s.leak_peak.value, 0.3, 1e-12);
  EXPECT_NEAR(s.leak_collective.value, 0.3, 1e-12);
  EXPECT_EQ(s.target_significant_peak_pct, 100.0);
  EXPECT_EQ(s.others_significant_peak_pct, 100.0);
  // Held regions that only jitter: leakage near 0 (rank leakage would score about 0.336 here).
  auto held = samples({1, 0, 0, 0, 0, 0, 0}, 3, 0.02);
  auto held2 = samples({0, 0, 0.9, 0, 0, 0, 0}, 3, 0.02);
  s = summarise_elasticity({{"walk", 0, &held}, {"wave", 2, &held2}}, nullptr, 500, 199, 2);
  EXPECT_NEAR(s.target_peak.value, 0.95, 0.01);
  EXPECT_LT(s.leak_peak.value, 0.05);
  // The interval brackets the estimate and is not a point.
  EXPECT_LE(s.leak_peak.lo, s.leak_peak.value);
  EXPECT_GE(s.leak_peak.hi, s.leak_peak.value);
  EXPECT_LT(s.target_peak.lo, s.target_peak.hi);
  EXPECT_LT(s.others_significant_peak_pct, 50.0);
  const std::string json = dump_json(s.to_json());
  EXPECT_NE(json.find("\"leakage_peak\":{\"value\":"), std::string::npos) << json;
}

}  // namespace
}  // namespace effort
