// The statistics the quality table's claims rest on: the Student-t interval of a mean over
// seeds and Welch's t-test between two recipes, against Debian's python3-scipy
// (tests/eval/seed_statistics_reference.py), and the verdict written from them.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "framework/eval/text_motion_metrics.h"
#include "framework/eval/two_sample.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(SeedStatistics, MatchScipy) {
  std::string out;
  ASSERT_EQ(
      test::run_command(
          "/usr/bin/python3 " + std::string(EFFORT_SOURCE_DIR) + "/tests/eval/seed_statistics_reference.py", &out),
      0)
      << "python3-scipy is needed for the reference values (tools/setup.sh --test installs it)\n"
      << out;
  std::istringstream in(out);
  int intervals = 0, tests = 0;
  for (std::string line; std::getline(in, line);) {
    YAML::Node n = YAML::Load(line);
    if (n["values"]) {
      const Interval i = interval95(n["values"].as<std::vector<double>>());
      EXPECT_NEAR(i.mean, n["mean"].as<double>(), 1e-12) << line;
      EXPECT_NEAR(i.half, n["half"].as<double>(), 1e-10) << line;
      EXPECT_NEAR(i.sd, n["sd"].as<double>(), 1e-12) << line;
      ++intervals;
      continue;
    }
    const WelchTest w = welch_test(n["a"].as<std::vector<double>>(), n["b"].as<std::vector<double>>());
    EXPECT_NEAR(w.t, n["t"].as<double>(), 1e-10) << line;
    EXPECT_NEAR(w.df, n["df"].as<double>(), 1e-9) << line;
    EXPECT_NEAR(w.p, n["p"].as<double>(), 1e-10) << line;
    ++tests;
  }
  EXPECT_EQ(intervals, 5);
  EXPECT_EQ(tests, 4);
}

TEST(SeedStatistics, TwoDrawsGiveAWideInterval) {
  // t_{0.975, 1} = 12.706: at two seeds the interval is 12.706 / 1.96 = 6.5x T2M's with the
  // sample sd (9.2x with T2M's population sd), the reason a two-seed "+-" said so little.
  const Interval i = interval95({0.043, 0.080});
  EXPECT_NEAR(i.half, 12.706204736174707 * i.sd / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(i.half / (1.96 * (0.0185) / std::sqrt(2.0)), 9.17, 0.01);
  // One draw has no interval.
  EXPECT_TRUE(std::isnan(interval95({0.5}).half));
  EXPECT_EQ(interval95({}).n, 0);
}

TEST(SeedStatistics, VerdictNeedsSignificanceAndAGapAboveTheFloor) {
  const WelchTest apart = welch_test({0.10, 0.11, 0.12}, {0.04, 0.05, 0.06});
  EXPECT_LT(apart.p, 0.05);
  EXPECT_EQ(separation_verdict(apart, 0.01), "separated");
  // The same test, but the gap (0.06) is within the spread of independent real samples.
  EXPECT_EQ(separation_verdict(apart, 0.07).rfind("not separated at this sample size", 0), 0u);
  const WelchTest close = welch_test({0.043, 0.080, 0.048}, {0.069, 0.069, 0.075});
  EXPECT_GT(close.p, 0.05);
  const std::string v = separation_verdict(close, 0.0);
  EXPECT_NE(v.find("not separated at this sample size (about "), std::string::npos) << v;
  EXPECT_GT(close.needed_per_side(), 3);
  // Significant, but 2 training seeds on a side: no claim is made from fewer than 3.
  const WelchTest two = welch_test({0.10, 0.12}, {0.04, 0.05, 0.06});
  EXPECT_NE(separation_verdict(two, 0.0).find("2 training seed(s) on a side, 3 needed"), std::string::npos)
      << separation_verdict(two, 0.0);
  // A vanishing difference needs a bounded number of seeds, not an overflow.
  EXPECT_EQ(welch_test({1.0, 1.1, 0.9}, {1.0 + 1e-9, 1.1, 0.9}).needed_per_side(), 1000000);
  // Fewer than 2 seeds on a side: no test at all.
  EXPECT_TRUE(std::isnan(welch_test({0.1}, {0.2, 0.3}).p));
}

}  // namespace
}  // namespace effort
