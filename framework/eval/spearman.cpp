#include "framework/eval/spearman.h"

#include <boost/math/distributions/students_t.hpp>
#include <boost/math/special_functions/beta.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "framework/core/error.h"

namespace effort {
namespace {

// Boost.Math's distributions, with a domain error (a statistic that is not a number) giving NaN
// instead of an exception: an undefined test is reported as undefined, like scipy does.
using StatisticsPolicy =
    boost::math::policies::policy<boost::math::policies::domain_error<boost::math::policies::ignore_error>,
                                  boost::math::policies::overflow_error<boost::math::policies::ignore_error>>;

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n, mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

}  // namespace

std::vector<double> average_ranks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double mean_rank = (static_cast<double>(i) + static_cast<double>(j)) / 2 + 1;
    for (size_t k = i; k <= j; ++k) r[order[k]] = mean_rank;
    i = j + 1;
  }
  return r;
}

double incomplete_beta(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  return boost::math::ibeta(a, b, x, StatisticsPolicy());
}

double student_t_two_sided(double t, double dof) {
  if (std::isnan(t) || !(dof > 0)) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(t)) return 0;
  // The upper tail as a complement, not 1 - cdf: p-values near 1e-12 keep their digits.
  return 2 * boost::math::cdf(boost::math::complement(
                 boost::math::students_t_distribution<double, StatisticsPolicy>(dof), std::abs(t)));
}

double student_t_quantile(double p, double dof) {
  if (!(dof > 0) || !(p > 0 && p < 1)) return std::numeric_limits<double>::quiet_NaN();
  return boost::math::quantile(boost::math::students_t_distribution<double, StatisticsPolicy>(dof), p);
}

Spearman spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) throw Error(ErrorCode::kInvalidArgument, "spearman", "x and y differ in length");
  for (size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw Error(ErrorCode::kInvalidArgument, "spearman", "a value is not finite");
  Spearman s;
  s.n = static_cast<int>(x.size());
  if (s.n < 3) {
    s.defined = false;
    return s;
  }
  const auto rx = average_ranks(x), ry = average_ranks(y);
  if (std::all_of(rx.begin(), rx.end(), [&](double r) { return r == rx[0]; }) ||
      std::all_of(ry.begin(), ry.end(), [&](double r) { return r == ry[0]; })) {
    s.defined = false;
    return s;
  }
  s.rho = std::clamp(pearson(rx, ry), -1.0, 1.0);
  if (s.n <= kSpearmanExactMax) {
    // Every pairing of y's ranks with x's, counted by the side of the observed rho it falls on
    // (with a relative tolerance, as scipy does, so that equal statistics compare equal).
    std::vector<double> perm = ry;
    std::sort(perm.begin(), perm.end());
    long total = 0, ge = 0, le = 0;
    const double tol = 1e-12 * std::max(1.0, std::abs(s.rho));
    do {
      const double r = pearson(rx, perm);
      ++total;
      ge += r >= s.rho - tol ? 1 : 0;
      le += r <= s.rho + tol ? 1 : 0;
    } while (std::next_permutation(perm.begin(), perm.end()));
    // Repeated ranks make next_permutation visit each distinct arrangement once, and each stands
    // for the same number of pairings, so the fractions are those over all n! pairings.
    s.p = std::min(1.0, 2.0 * std::min(static_cast<double>(ge), static_cast<double>(le)) / static_cast<double>(total));
    s.exact = true;
    return s;
  }
  const double dof = s.n - 2;
  const double denom = (1 - s.rho) * (1 + s.rho);
  s.p = denom <= 0 ? 0 : student_t_two_sided(s.rho * std::sqrt(dof / denom), dof);
  return s;
}

double mean_abs_rho_independent(int n) {
  if (n < 2) return 0;
  if (n > kSpearmanExactMax) return std::sqrt(2.0 / (M_PI * (n - 1)));
  std::vector<int> perm(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = i;
  const double scale = 6.0 / (static_cast<double>(n) * (static_cast<double>(n) * n - 1));
  double sum = 0;
  long total = 0;
  do {
    long d2 = 0;
    for (int i = 0; i < n; ++i)
      d2 += static_cast<long>(perm[static_cast<size_t>(i)] - i) * (perm[static_cast<size_t>(i)] - i);
    sum += std::fabs(1 - scale * static_cast<double>(d2));
    ++total;
  } while (std::next_permutation(perm.begin(), perm.end()));
  return sum / static_cast<double>(total);
}

}  // namespace effort
