// Spearman's rho and its p-value against an independent implementation: the reference values
// are computed at test time by Debian's python3-scipy (tests/eval/spearman_reference.py).
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "framework/eval/spearman.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(Spearman, AverageRanksShareTies) {
  EXPECT_EQ(average_ranks({10, 20, 20, 5}), (std::vector<double>{2, 3.5, 3.5, 1}));
  EXPECT_EQ(average_ranks({1, 1, 1}), (std::vector<double>{2, 2, 2}));
}

TEST(Spearman, HandComputedCases) {
  // Perfectly monotone, 7 points: rho 1, and only 1 of the 5040 pairings is as extreme on
  // each side, so the exact two-sided p is 2 / 5040.
  Spearman s = spearman({0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3}, {1, 2, 3, 4, 5, 6, 7});
  EXPECT_DOUBLE_EQ(s.rho, 1.0);
  EXPECT_TRUE(s.exact);
  EXPECT_NEAR(s.p, 2.0 / 5040, 1e-15);
  // sum d^2 = 2 over 5 points: rho = 1 - 6 * 2 / (5 * 24) = 0.9.
  s = spearman({1, 2, 3, 4, 5}, {1, 3, 2, 4, 5});
  EXPECT_NEAR(s.rho, 0.9, 1e-12);
  // A constant variable has no correlation to speak of.
  s = spearman({1, 2, 3}, {4, 4, 4});
  EXPECT_FALSE(s.defined);
  EXPECT_DOUBLE_EQ(s.p, 1.0);
  EXPECT_THROW(spearman({1, 2}, {1}), Error);
  EXPECT_THROW(spearman({1, 2, 3}, {1, std::nan(""), 3}), Error);
}

TEST(Spearman, MeanAbsRhoOfIndependentOrders) {
  // 3 points: the 6 orderings have rho 1, 0.5, 0.5, -0.5, -0.5, -1, so the mean |rho| is 2/3.
  EXPECT_NEAR(mean_abs_rho_independent(3), 2.0 / 3, 1e-12);
  // 7 points: 1694 / 5040 = 0.33611, as scipy.stats.spearmanr over itertools.permutations(range(7)) gives.
  EXPECT_NEAR(mean_abs_rho_independent(7), 1694.0 / 5040, 1e-12);
  // Past the exact range, rho's normal limit: within 3 % of the exact value at the boundary.
  EXPECT_NEAR(mean_abs_rho_independent(10), std::sqrt(2.0 / (M_PI * 9)), 1e-12);
  EXPECT_NEAR(std::sqrt(2.0 / (M_PI * 8)) / mean_abs_rho_independent(9), 1.0, 0.03);
  EXPECT_GT(mean_abs_rho_independent(9), mean_abs_rho_independent(10));
  EXPECT_EQ(mean_abs_rho_independent(1), 0.0);
}

TEST(Spearman, MatchesScipy) {
  std::string out;
  ASSERT_EQ(test::run_command(
                "/usr/bin/python3 " + std::string(EFFORT_SOURCE_DIR) + "/tests/eval/spearman_reference.py", &out),
            0)
      << "python3-scipy is needed for the reference values (tools/setup.sh --test installs it)\n"
      << out;
  std::istringstream in(out);
  int cases = 0, betas = 0;
  for (std::string line; std::getline(in, line);) {
    YAML::Node n = YAML::Load(line);
    if (n["betainc"]) {
      EXPECT_NEAR(incomplete_beta(n["a"].as<double>(), n["b"].as<double>(), n["x"].as<double>()),
                  n["betainc"].as<double>(), 1e-12)
          << line;
      ++betas;
      continue;
    }
    Spearman s = spearman(n["x"].as<std::vector<double>>(), n["y"].as<std::vector<double>>());
    EXPECT_NEAR(s.rho, n["rho"].as<double>(), 1e-12) << line;
    if (n["p_exact"]) {
      EXPECT_TRUE(s.exact) << line;
      EXPECT_NEAR(s.p, n["p_exact"].as<double>(), 1e-12) << line;
    } else {
      EXPECT_FALSE(s.exact) << line;
      EXPECT_NEAR(s.p, n["p_t"].as<double>(), 1e-9 * std::max(1.0, n["p_t"].as<double>())) << line;
      EXPECT_NEAR(s.p / std::max(n["p_t"].as<double>(), 1e-300), 1.0, 1e-6) << line;
    }
    ++cases;
  }
  EXPECT_EQ(cases, 8);
  EXPECT_EQ(betas, 4);
}

}  // namespace
}  // namespace effort
