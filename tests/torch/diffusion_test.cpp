#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "framework/core/error.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/diffusion/noise_schedule.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(NoiseSchedule, ScaledLinearBetasMatchHandComputedValues) {
  NoiseSchedule s;
  ASSERT_EQ(s.steps(), 1000);
  EXPECT_NEAR(s.beta(0), 0.00085, 1e-15);
  EXPECT_NEAR(s.beta(999), 0.012, 1e-15);
  double mid = std::sqrt(0.00085) + 500.0 / 999.0 * (std::sqrt(0.012) - std::sqrt(0.00085));
  EXPECT_NEAR(s.beta(500), mid * mid, 1e-15);
  EXPECT_NEAR(s.alpha_bar(1), (1 - 0.00085) * (1 - s.beta(1)), 1e-15);
  EXPECT_NEAR(s.alpha(10) * s.alpha(10) + s.sigma(10) * s.sigma(10), 1.0, 1e-12);
  EXPECT_THROW(NoiseSchedule(1000, 0.1, 0.01), Error);
  EXPECT_THROW(NoiseSchedule(1000, 0.00085, 0.012, "cosine_typo"), Error);
}

TEST(NoiseSchedule, VPredictionRecoversCleanSampleAndNoise) {
  NoiseSchedule s;
  torch::manual_seed(0);
  auto x = torch::randn({4, 3, 7, 2}, torch::kFloat64), eps = torch::randn({4, 3, 7, 2}, torch::kFloat64);
  auto t = torch::tensor({0, 10, 500, 999}, torch::kLong);
  auto xt = s.add_noise(x, eps, t);
  auto v = s.v_target(x, eps, t);
  EXPECT_LT((s.x0_from_v(xt, v, t) - x).abs().max().item<double>(), 1e-12);
  EXPECT_LT((s.eps_from_v(xt, v, t) - eps).abs().max().item<double>(), 1e-12);
  // v = alpha eps - sigma x, element by element.
  EXPECT_NEAR(v[2][0][0][0].item<double>(),
              s.alpha(500) * eps[2][0][0][0].item<double>() - s.sigma(500) * x[2][0][0][0].item<double>(), 1e-12);
  EXPECT_THROW(s.add_noise(x, eps, torch::tensor({0, 1, 2, 1000}, torch::kLong)), Error);
}

TEST(Ddim, TimestepsAreEvenlySpacedFromNoisiest) {
  auto ts = ddim_timesteps(1000, 50);
  ASSERT_EQ(ts.size(), 50u);
  EXPECT_EQ(ts.front(), 980);
  EXPECT_EQ(ts.back(), 0);
  EXPECT_EQ(ts[0] - ts[1], 20);
  EXPECT_THROW(ddim_timesteps(1000, 0), Error);
  EXPECT_THROW(ddim_timesteps(1000, 1001), Error);
}

TEST(Ddim, OracleModelLandsExactlyOnTheData) {
  // A model that knows the clean sample x0 predicts the exact v at every step; DDIM with eta 0
  // must then return x0 whatever the step count.
  NoiseSchedule s;
  torch::manual_seed(1);
  auto x0 = torch::randn({2, 5, 7, 4}, torch::kFloat64);
  VelocityModel oracle = [&](const torch::Tensor& z, const torch::Tensor& t, const std::vector<Branch>&) {
    auto x = x0.repeat({z.size(0) / x0.size(0), 1, 1, 1});
    auto alpha = torch::empty({z.size(0), 1, 1, 1}, torch::kFloat64), sigma = torch::empty_like(alpha);
    for (int64_t i = 0; i < z.size(0); ++i) {
      alpha[i] = s.alpha(static_cast<int>(t[i].item<int64_t>()));
      sigma[i] = s.sigma(static_cast<int>(t[i].item<int64_t>()));
    }
    auto eps = (z - alpha * x) / sigma;
    return alpha * eps - sigma * x;
  };
  for (int steps : {1, 10, 50}) {
    DdimOptions o;
    o.steps = steps;
    auto out = ddim_sample(s, oracle, torch::randn({2, 5, 7, 4}, torch::kFloat64), o);
    EXPECT_LT((out - x0).abs().max().item<double>(), 1e-9) << steps;
  }
}

// One DDIM step and whole 10-step trajectories, with and without guidance, against an
// independent implementation (tests/torch/ddim_reference.py on python3-torch, run here) with an
// analytic velocity model that is nonlinear in z and t: unlike the oracle above, a wrong
// intermediate update would change the result.
TEST(Ddim, TrajectoriesMatchAnIndependentPythonImplementation) {
  std::string out;
  ASSERT_EQ(
      test::run_command("/usr/bin/python3 " + std::string(EFFORT_SOURCE_DIR) + "/tests/torch/ddim_reference.py", &out),
      0)
      << out;
  NoiseSchedule s;  // 1000 steps, scaled linear 0.00085 -> 0.012
  VelocityModel analytic = [](const torch::Tensor& z, const torch::Tensor& t, const std::vector<Branch>& rows) {
    auto tt = (t.to(torch::kFloat64) / 1000.0).view({-1, 1, 1});
    auto cond = torch::tanh(z) * (0.5 + tt) + 0.1 * torch::sin(3 * z) - 0.2 * tt * z;
    auto uncond = 0.3 * z - 0.05 * torch::cos(z) * tt;
    std::vector<double> is_cond;
    for (Branch b : rows) is_cond.push_back(b == Branch::kConditional ? 1.0 : 0.0);
    auto m = torch::tensor(is_cond, torch::kFloat64).view({-1, 1, 1});
    return m * cond + (1 - m) * uncond;
  };
  auto z_T = torch::sin(torch::arange(24, torch::kFloat64) * 0.7).view({2, 3, 4}) * 1.5;
  std::istringstream in(out);
  int cases = 0;
  for (std::string line; std::getline(in, line);) {
    YAML::Node n = YAML::Load(line);
    DdimOptions o;
    o.steps = n["steps"].as<int>();
    o.guidance = n["guidance"].as<double>();
    auto got = ddim_sample(s, analytic, z_T.clone(), o).flatten();
    auto want = torch::tensor(n["z"].as<std::vector<double>>(), torch::kFloat64);
    EXPECT_LT((got - want).abs().max().item<double>(), 1e-12) << line.substr(0, 60);
    ++cases;
  }
  EXPECT_EQ(cases, 4);
}

// A model whose velocity says which branch each row is: conditional 2, no text 0.5, reference
// effort -1; rows also carry z so that a mix-up of the repeated batch shows.
torch::Tensor branch_velocity(const torch::Tensor& z, const std::vector<Branch>& rows) {
  std::vector<double> per_row;
  for (Branch b : rows) per_row.push_back(b == Branch::kConditional ? 2.0 : b == Branch::kNoText ? 0.5 : -1.0);
  return torch::tensor(per_row, torch::kFloat64).view({-1, 1}) + z;
}

TEST(Ddim, GuidanceUsesOneBatchedPassAndDropsOnlyTheText) {
  int calls = 0;
  VelocityModel m = [&](const torch::Tensor& z, const torch::Tensor& t, const std::vector<Branch>& rows) {
    ++calls;
    EXPECT_EQ(z.size(0), 6);
    EXPECT_EQ(t.size(0), 6);
    EXPECT_EQ(rows, (std::vector<Branch>{Branch::kConditional, Branch::kConditional, Branch::kConditional,
                                         Branch::kNoText, Branch::kNoText, Branch::kNoText}));
    return branch_velocity(z, rows);
  };
  auto z = torch::tensor({0.1, 0.2, 0.3}, torch::kFloat64).view({3, 1});
  auto v = guided_velocity(m, z, torch::zeros({3}, torch::kLong), 7.5);
  EXPECT_EQ(calls, 1);
  for (int64_t i = 0; i < 3; ++i) {
    const double zi = z[i][0].item<double>();
    EXPECT_NEAR(v[i][0].item<double>(), (0.5 + zi) + 7.5 * ((2.0 + zi) - (0.5 + zi)), 1e-12) << i;
  }
}

TEST(Ddim, EffortGuidanceAddsAReferenceEffortBranchToTheSamePass) {
  std::vector<Branch> seen;
  VelocityModel m = [&](const torch::Tensor& z, const torch::Tensor&, const std::vector<Branch>& rows) {
    seen = rows;
    return branch_velocity(z, rows);
  };
  auto z = torch::tensor({0.1, 0.2}, torch::kFloat64).view({2, 1});
  auto t = torch::zeros({2}, torch::kLong);
  auto v = guided_velocity(m, z, t, 2.5, 3.0);
  ASSERT_EQ(seen.size(), 6u);
  EXPECT_EQ(seen[4], Branch::kReferenceEffort);
  // v_u + w (v_c - v_u) + w_e (v_c - v_r): 0.5 + 2.5 * 1.5 + 3 * 3 (+ z, which cancels in the differences)
  EXPECT_NEAR(v[1][0].item<double>(), 0.5 + 0.2 + 2.5 * 1.5 + 3.0 * 3.0, 1e-12);
  // Without text guidance (w = 1) only the conditional and reference rows are evaluated.
  v = guided_velocity(m, z, t, 1.0, 3.0);
  EXPECT_EQ(seen, (std::vector<Branch>{Branch::kConditional, Branch::kConditional, Branch::kReferenceEffort,
                                       Branch::kReferenceEffort}));
  EXPECT_NEAR(v[0][0].item<double>(), 2.0 + 0.1 + 3.0 * 3.0, 1e-12);
  // And with neither, one row per sample.
  v = guided_velocity(m, z, t, 1.0, 0.0);
  EXPECT_EQ(seen.size(), 2u);
  EXPECT_NEAR(v[0][0].item<double>(), 2.1, 1e-12);
}

TEST(Ddim, TheStepHookDropsRowsAndStopsWhenNoneIsLeft) {
  NoiseSchedule s;
  VelocityModel zero = [](const torch::Tensor& z, const torch::Tensor&, const std::vector<Branch>&) {
    return torch::zeros_like(z);
  };
  DdimOptions o;
  o.steps = 10;
  // A hook that keeps both rows for two steps, then only the second, then none: the model gets the
  // rows kept, and DDIM stops when none is left.
  struct Stop : DdimHooks {
    int seen = 0;
    std::vector<int64_t> rows_seen;
    std::vector<bool> keep(int step, int steps, int64_t rows) override {
      seen = step;
      rows_seen.push_back(rows);
      EXPECT_EQ(steps, 10);
      if (step < 3) return std::vector<bool>(rows, true);
      if (step == 3) return {false, true};
      return std::vector<bool>(rows, false);
    }
  } stop;
  const auto out = ddim_sample(s, zero, torch::randn({2, 4}), o, &stop);
  EXPECT_EQ(out.size(0), 0);
  EXPECT_EQ(stop.seen, 4);
  EXPECT_EQ(stop.rows_seen, (std::vector<int64_t>{2, 2, 2, 1}));
}

}  // namespace
}  // namespace effort
