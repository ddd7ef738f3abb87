#pragma once
// Comparing two recipes over their training seeds: Welch's t-test, and the verdict the project's
// claims are written with ("separated" or "not separated at this sample size").
#include <string>
#include <vector>

namespace effort {

/// Welch's unequal-variances t-test of two independent samples, two-sided (as
/// scipy.stats.ttest_ind(a, b, equal_var=False)).
struct WelchTest {
  double mean_a = 0, mean_b = 0, diff = 0;  // diff = mean_a - mean_b
  double sd_a = 0, sd_b = 0;                // sample sds (n - 1)
  double t = 0, df = 0, p = 1;              // NaN where a side has fewer than 2 values or neither varies
  int n_a = 0, n_b = 0;
  /// Draws per side a two-sided 5 % test would need for 80 % power at this difference and these
  /// spreads (normal approximation, (z_0.975 + z_0.8)^2 (sd_a^2 + sd_b^2) / diff^2); 0 where undefined.
  int needed_per_side() const;
};
WelchTest welch_test(const std::vector<double>& a, const std::vector<double>& b);
/// The same from each side's mean, sample sd and size (what a results file keeps of its runs).
WelchTest welch_from_summary(double mean_a, double sd_a, int n_a, double mean_b, double sd_b, int n_b);

/// The fewest training seeds a side may have for a "better than" (the project's rule for claims).
inline constexpr int kMinTrainingSeeds = 3;

/// A claim's verdict: "not separated" below kMinTrainingSeeds a side; "separated" where p < 0.05 and |diff| exceeds
/// `floor_sd` (the spread of the metric between independent real samples; 0 where there is none), else "not separated
/// at this sample size (N per side would be needed)".
std::string separation_verdict(const WelchTest& w, double floor_sd);

}  // namespace effort
