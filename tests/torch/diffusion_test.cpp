#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/error.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/diffusion/noise_schedule.h"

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
  EXPECT_NEAR(v[2][0][0][0].item<double>(), s.alpha(500) * eps[2][0][0][0].item<double>() - s.sigma(500) * x[2][0][0][0].item<double>(), 1e-12);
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
  VelocityModel oracle = [&](const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor&) {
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

TEST(Ddim, GuidanceUsesOneBatchedPassAndDropsOnlyTheText) {
  int calls = 0;
  VelocityModel m = [&](const torch::Tensor& z, const torch::Tensor&, const torch::Tensor& drop) {
    ++calls;
    EXPECT_EQ(z.size(0), 6);
    EXPECT_EQ(drop.sum().item<int64_t>(), 3);
    EXPECT_FALSE(drop[0].item<bool>());
    EXPECT_TRUE(drop[5].item<bool>());
    // Conditional branch predicts 2, unconditional 0.5.
    return torch::where(drop.view({-1, 1}), torch::full_like(z, 0.5), torch::full_like(z, 2.0));
  };
  auto v = guided_velocity(m, torch::zeros({3, 4}), torch::zeros({3}, torch::kLong), 7.5);
  EXPECT_EQ(calls, 1);
  EXPECT_NEAR(v[0][0].item<double>(), 0.5 + 7.5 * (2.0 - 0.5), 1e-6);
}

TEST(Ddim, StepCallbackCanCancel) {
  NoiseSchedule s;
  VelocityModel zero = [](const torch::Tensor& z, const torch::Tensor&, const torch::Tensor&) { return torch::zeros_like(z); };
  DdimOptions o;
  o.steps = 10;
  int seen = 0;
  o.on_step = [&](int i, int n) { seen = i; EXPECT_EQ(n, 10); return i < 3; };
  EXPECT_THROW(ddim_sample(s, zero, torch::randn({1, 4}), o), Error);
  EXPECT_EQ(seen, 3);
}

}  // namespace
}  // namespace effort
