#include "framework/eval/two_sample.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "framework/eval/spearman.h"
#include "framework/eval/text_motion_metrics.h"

namespace effort {

WelchTest welch_test(const std::vector<double>& a, const std::vector<double>& b) {
  const Interval ia = interval95(a), ib = interval95(b);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return welch_from_summary(a.empty() ? nan : ia.mean, a.size() < 2 ? nan : ia.sd, ia.n, b.empty() ? nan : ib.mean,
                            b.size() < 2 ? nan : ib.sd, ib.n);
}

WelchTest welch_from_summary(double mean_a, double sd_a, int n_a, double mean_b, double sd_b, int n_b) {
  WelchTest w;
  w.n_a = n_a;
  w.n_b = n_b;
  w.mean_a = mean_a, w.sd_a = sd_a, w.mean_b = mean_b, w.sd_b = sd_b;
  w.diff = w.mean_a - w.mean_b;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (w.n_a < 2 || w.n_b < 2) {
    w.t = w.df = w.p = nan;
    return w;
  }
  const double va = w.sd_a * w.sd_a / w.n_a, vb = w.sd_b * w.sd_b / w.n_b;
  if (!(va + vb > 0)) {
    w.t = w.df = w.p = nan;
    return w;
  }
  w.t = w.diff / std::sqrt(va + vb);
  w.df = (va + vb) * (va + vb) / (va * va / (w.n_a - 1) + vb * vb / (w.n_b - 1));
  w.p = student_t_two_sided(w.t, w.df);
  return w;
}

int WelchTest::needed_per_side() const {
  constexpr double kZ = 1.959963984540054 + 0.8416212335729143;
  const double spread = sd_a * sd_a + sd_b * sd_b;
  if (!std::isfinite(spread) || !(std::fabs(diff) > 0)) return 0;
  // Clamped in double: a vanishing difference needs more seeds than an int holds.
  return static_cast<int>(std::min(1e6, std::ceil(kZ * kZ * spread / (diff * diff))));
}

std::string separation_verdict(const WelchTest& w, double floor_sd) {
  if (w.n_a < kMinTrainingSeeds || w.n_b < kMinTrainingSeeds)
    return "not separated at this sample size (" + std::to_string(std::min(w.n_a, w.n_b)) +
           " training seed(s) on a side, " + std::to_string(kMinTrainingSeeds) + " needed for a claim)";
  const double floor = std::isfinite(floor_sd) ? floor_sd : 0.0;
  if (std::isfinite(w.p) && w.p < 0.05 && std::fabs(w.diff) > floor) return "separated";
  const int n = w.needed_per_side();
  return "not separated at this sample size" +
         (n > 0 ? " (about " + std::to_string(std::max(n, w.n_a + 1)) + " training seeds per side would be needed)"
                : std::string());
}

}  // namespace effort
