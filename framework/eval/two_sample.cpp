#include "framework/eval/two_sample.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "framework/eval/spearman.h"

namespace effort {

namespace {

void mean_sd(const std::vector<double>& v, double& mean, double& sd) {
  mean = v.empty() ? std::numeric_limits<double>::quiet_NaN() : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  if (v.size() < 2) {
    sd = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  double s = 0;
  for (double x : v) s += (x - mean) * (x - mean);
  sd = std::sqrt(s / (v.size() - 1.0));
}

}  // namespace

WelchTest welch_test(const std::vector<double>& a, const std::vector<double>& b) {
  double ma, sa, mb, sb;
  mean_sd(a, ma, sa);
  mean_sd(b, mb, sb);
  return welch_from_summary(ma, sa, static_cast<int>(a.size()), mb, sb, static_cast<int>(b.size()));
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
  return static_cast<int>(std::ceil(kZ * kZ * spread / (diff * diff)));
}

std::string separation_verdict(const WelchTest& w, double floor_sd) {
  const double floor = std::isfinite(floor_sd) ? floor_sd : 0.0;
  if (std::isfinite(w.p) && w.p < 0.05 && std::fabs(w.diff) > floor) return "separated";
  const int n = w.needed_per_side();
  return "not separated at this sample size" +
         (n > 0 ? " (about " + std::to_string(std::max(n, w.n_a + 1)) + " training seeds per side would be needed)"
                : std::string());
}

}  // namespace effort
