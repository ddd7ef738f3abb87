#pragma once
// Spearman's rank correlation with its two-sided p-value: the statistic behind the paper's
// structural and Laban monotonicity (a pair is "controlled" when p < 0.05 and rho > 0.5).
#include <vector>

namespace effort {

/// The correlation of paired samples and how it was tested.
struct Spearman {
  double rho = 0;  // Pearson's correlation of the average ranks
  double p = 1;    // two-sided
  int n = 0;
  bool exact = false;   // p from every permutation (n <= kExactMax), else the t approximation
  bool defined = true;  // false when a variable is constant (rho 0, p 1 reported)
};

/// Sample sizes up to this get an exact p-value.
constexpr int kSpearmanExactMax = 9;

/// 1-based ranks, ties given the mean of the ranks they span.
std::vector<double> average_ranks(const std::vector<double>& v);

/// Spearman's rho of x and y. p-value: for n <= 9, exact over all n! pairings of the ranks,
/// two-sided as scipy.stats.permutation_test defines it (twice the smaller one-sided tail, at
/// most 1); for larger n, Student's t with n - 2 degrees of freedom on
/// t = rho sqrt((n - 2) / (1 - rho^2)), as scipy.stats.spearmanr does.
Spearman spearman(const std::vector<double>& x, const std::vector<double>& y);

/// The mean |rho| of n pairs whose orders are independent: the leakage a region scores when its
/// effort ignores the scale entirely. Exact over all n! orderings for n <= kSpearmanExactMax (2/3
/// for 3, 0.336 for 7), else sqrt(2 / (pi (n - 1))), rho's normal limit; 0 below 2 pairs.
double mean_abs_rho_independent(int n);

/// Two-sided p-value of Student's t with `dof` degrees of freedom (Boost.Math's distribution).
double student_t_two_sided(double t, double dof);

/// The quantile of Student's t with `dof` degrees of freedom at probability `p` in (0, 1)
/// (NaN where dof is not positive): t_{0.975, n-1} is the 95 % interval's factor.
double student_t_quantile(double p, double dof);

/// The regularised incomplete beta function I_x(a, b) (Boost.Math's ibeta), what the t tail is.
double incomplete_beta(double a, double b, double x);

}  // namespace effort
