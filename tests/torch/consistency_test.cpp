// Latent consistency distillation's pieces against values worked out by hand: LCM's boundary
// scalings, the sampling timesteps of 1, 2 and 4 steps, the consistency output, the per-row
// guided velocity, and one step's loss on linear toy networks.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "framework/core/error.h"
#include "framework/diffusion/consistency.h"
#include "framework/diffusion/consistency_loss.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/diffusion/noise_schedule.h"

namespace effort {
namespace {

TEST(Consistency, BoundaryScalingsAreLcms) {
  const ConsistencyScalings zero = consistency_scalings(0);
  EXPECT_EQ(zero.skip, 1.0);
  EXPECT_EQ(zero.out, 0.0);
  // sigma_data 0.5, the timestep times 10: at t = 19, (190^2 + 0.25).
  const ConsistencyScalings c = consistency_scalings(19);
  EXPECT_DOUBLE_EQ(c.skip, 0.25 / (190.0 * 190.0 + 0.25));
  EXPECT_DOUBLE_EQ(c.out, 190.0 / std::sqrt(190.0 * 190.0 + 0.25));
}

TEST(Consistency, SamplingTimestepsAreEvenlySpacedGridPointsFromTheTop) {
  EXPECT_EQ(consistency_timesteps(1000, 20, 1), (std::vector<int>{999}));
  EXPECT_EQ(consistency_timesteps(1000, 20, 2), (std::vector<int>{999, 499}));
  EXPECT_EQ(consistency_timesteps(1000, 20, 4), (std::vector<int>{999, 759, 519, 279}));
  const std::vector<int> grid = consistency_grid(1000, 20);
  ASSERT_EQ(grid.size(), 50u);
  EXPECT_EQ(grid.front(), 19);
  EXPECT_EQ(grid.back(), 999);
  EXPECT_THROW(consistency_timesteps(1000, 20, 0), Error);
  EXPECT_THROW(consistency_timesteps(1000, 20, 51), Error);
  EXPECT_THROW(consistency_grid(1000, 0), Error);
  DdimOptions opt;
  opt.steps = 4;
  opt.consistency = true;
  EXPECT_EQ(sampler_timesteps(1000, opt), consistency_timesteps(1000, 20, 4));
  opt.consistency = false;
  EXPECT_EQ(sampler_timesteps(1000, opt), ddim_timesteps(1000, 4));
}

TEST(Consistency, TheOutputIsTheInputAtTimeZeroAndTheCleanEstimateAbove) {
  const NoiseSchedule sched;
  torch::manual_seed(1);
  const torch::Tensor z = torch::randn({2, 3, 7, 8}), v = torch::randn({2, 3, 7, 8});
  EXPECT_TRUE(torch::allclose(consistency_output(sched, z, v, torch::zeros({2}, torch::kLong)), z));
  const torch::Tensor t = torch::tensor({499, 999}, torch::kLong);
  EXPECT_TRUE(torch::allclose(consistency_output(sched, z, v, t), sched.x0_from_v(z, v, t), 1e-5, 1e-6));
}

TEST(Consistency, PerRowGuidanceIsTheScalarGuidanceRowByRow) {
  torch::manual_seed(2);
  const torch::Tensor z = torch::randn({3, 2, 7, 8}), t = torch::tensor({10, 500, 900}, torch::kLong);
  const torch::Tensor shift = torch::randn({1, 2, 7, 8});
  const VelocityModel model = [&](const torch::Tensor& zz, const torch::Tensor&, const std::vector<Branch>& rows) {
    auto out = zz.clone();
    for (size_t i = 0; i < rows.size(); ++i)
      if (rows[i] == Branch::kNoText) out[static_cast<int64_t>(i)] = 0.3 * zz[static_cast<int64_t>(i)] + shift[0];
    return out;
  };
  const torch::Tensor w = torch::tensor({1.5f, 2.5f, 7.5f});
  const torch::Tensor rows = guided_velocity(model, z, t, w);
  for (int64_t i = 0; i < 3; ++i) {
    const torch::Tensor one = guided_velocity(model, z.narrow(0, i, 1), t.narrow(0, i, 1), w[i].item<double>());
    EXPECT_TRUE(torch::allclose(rows.narrow(0, i, 1), one, 1e-6, 1e-6)) << i;
  }
}

// Fresh noise that is the same constant at every step, to follow a step by hand.
class ConstantNoise : public DdimHooks {
 public:
  explicit ConstantNoise(double value) : value_(value) {}
  torch::Tensor fresh_noise(int, const torch::Tensor& like) override { return torch::full_like(like, value_); }

 private:
  double value_;
};

TEST(Consistency, TheShareOfFreshNoiseMixesItWithTheNoiseTheStepsEstimateImplies) {
  const NoiseSchedule sched;
  // v = 0 everywhere: the clean estimate at t is c_skip z + c_out alpha_t z.
  const VelocityModel zero = [](const torch::Tensor& z, const torch::Tensor&, const std::vector<Branch>&) {
    return torch::zeros_like(z);
  };
  auto by_hand = [&](double gamma, double fresh) {
    const double z = 1.0;
    const ConsistencyScalings a = consistency_scalings(999), b = consistency_scalings(499);
    const double x0 = a.skip * z + a.out * sched.alpha(999) * z;
    const double own = (z - sched.alpha(999) * x0) / sched.sigma(999);
    const double z1 = sched.alpha(499) * x0 + sched.sigma(499) * (gamma * fresh + std::sqrt(1 - gamma * gamma) * own);
    return b.skip * z1 + b.out * sched.alpha(499) * z1;
  };
  DdimOptions opt;
  opt.steps = 2;
  opt.consistency = true;
  for (double gamma : {1.0, 0.6, 0.0}) {
    opt.consistency_noise = gamma;
    ConstantNoise half(0.5);
    const double got = ddim_sample(sched, zero, torch::ones({1, 1, 1, 1}), opt, &half).item<double>();
    EXPECT_NEAR(got, by_hand(gamma, 0.5), 1e-6) << gamma;
  }
  // None of it: the fresh noise does not matter.
  opt.consistency_noise = 0;
  ConstantNoise other(-2.0), half(0.5);
  EXPECT_NEAR(ddim_sample(sched, zero, torch::ones({1, 1, 1, 1}), opt, &other).item<double>(),
              ddim_sample(sched, zero, torch::ones({1, 1, 1, 1}), opt, &half).item<double>(), 1e-6);
}

/// The hand computations' linear networks (see below) and their one latent.
ConsistencyNetworks linear_toys() {
  ConsistencyNetworks nets;
  nets.teacher = [](const torch::Tensor& z, const torch::Tensor&, const std::vector<Branch>& rows) {
    EXPECT_EQ(rows, (std::vector<Branch>{Branch::kConditional, Branch::kNoText}));
    return torch::cat({0.2 * z.narrow(0, 0, 1), -0.1 * z.narrow(0, 1, 1)});
  };
  nets.target = [](const torch::Tensor& z, const torch::Tensor&) { return 0.4 * z; };
  nets.student = [](const torch::Tensor& z, const torch::Tensor&) { return 0.5 * z; };
  return nets;
}
ConsistencyBatch one_latent() {
  ConsistencyBatch b;
  b.z0 = torch::ones({1, 1, 1, 1});
  b.eps = torch::full({1, 1, 1, 1}, 0.5);
  b.t = torch::tensor({39}, torch::kLong);
  b.w = torch::tensor({3.0f});
  b.mask = torch::ones({1, 1}, torch::kBool);
  return b;
}
/// LCM's f at timestep t of a latent z whose v prediction is vz.
double lcm_f(int t, double z, double vz, double alpha, double sigma) {
  const double k = 10.0 * t, skip = 0.25 / (k * k + 0.25), out = k / std::sqrt(k * k + 0.25);
  return skip * z + out * (alpha * z - sigma * vz);
}

// One latent, linear networks: the teacher's branches v_c = 0.2 z, v_u = -0.1 z at w = 3 (so the
// guided v = 0.8 z), the target's v = 0.4 z, the student's v = 0.5 z; z0 = 1, eps = 0.5, t = 39,
// skip 20 (t' = 19).
TEST(Consistency, TheLossOfOneStepIsTheHandComputedOne) {
  const NoiseSchedule sched;
  ConsistencyNetworks nets = linear_toys();
  ConsistencyBatch b = one_latent();

  const double a = sched.alpha(39), s = sched.sigma(39), a2 = sched.alpha(19), s2 = sched.sigma(19);
  const double zt = a * 1.0 + s * 0.5, v = 0.8 * zt;
  const double x0 = a * zt - s * v, eps = s * zt + a * v;
  const double zlo = a2 * x0 + s2 * eps;
  const double target = lcm_f(19, zlo, 0.4 * zlo, a2, s2), online = lcm_f(39, zt, 0.5 * zt, a, s);
  const double d = online - target;

  DistillSettings l2;
  l2.loss = "l2";
  EXPECT_NEAR(consistency_loss(sched, l2, nets, b).item<double>(), d * d, 1e-6 * d * d + 1e-9);
  DistillSettings huber;  // pseudo-Huber at c = 0.001
  EXPECT_NEAR(consistency_loss(sched, huber, nets, b).item<double>(), std::sqrt(d * d + 1e-6) - 1e-3, 1e-6);
  // A padded frame adds nothing; the normaliser divides.
  b.z0 = torch::ones({1, 2, 1, 1});
  b.eps = torch::full({1, 2, 1, 1}, 0.5);
  b.mask = torch::tensor({true, false}).view({1, 2});
  b.normaliser = 4;
  EXPECT_NEAR(consistency_loss(sched, l2, nets, b).item<double>(), d * d / 4, 1e-6 * d * d + 1e-9);
}

TEST(Consistency, TheTeachersRefinedCleanEstimateIsWhereItsStepGoes) {
  // A teacher whose sampler steers its clean estimate (the effort term): the step goes on with
  // the steered estimate and the noise estimate as predicted (DDIM's refine_x0).
  const NoiseSchedule sched;
  ConsistencyNetworks nets = linear_toys();
  int64_t refined_at = -1;
  nets.refine_x0 = [&](const torch::Tensor& x0, const torch::Tensor& t) {
    refined_at = t[0].item<int64_t>();
    return 0.9 * x0 + 0.05;
  };
  ConsistencyBatch b = one_latent();
  const double a = sched.alpha(39), s = sched.sigma(39), a2 = sched.alpha(19), s2 = sched.sigma(19);
  const double zt = a * 1.0 + s * 0.5, v = 0.8 * zt;
  const double x0 = 0.9 * (a * zt - s * v) + 0.05, eps = s * zt + a * v;
  const double zlo = a2 * x0 + s2 * eps;
  const double d = lcm_f(39, zt, 0.5 * zt, a, s) - lcm_f(19, zlo, 0.4 * zlo, a2, s2);
  DistillSettings l2;
  l2.loss = "l2";
  EXPECT_NEAR(consistency_loss(sched, l2, nets, b).item<double>(), d * d, 2e-5 * d * d);  // float32
  EXPECT_EQ(refined_at, 39);
}

TEST(Consistency, APenaltyOnTheStudentsOutputIsAddedAsItIs) {
  const NoiseSchedule sched;
  ConsistencyNetworks nets = linear_toys();
  ConsistencyBatch b = one_latent();
  DistillSettings l2;
  l2.loss = "l2";
  const double without = consistency_loss(sched, l2, nets, b).item<double>();
  nets.penalty = [](const torch::Tensor& online) { return 3.0 * online.sum(); };
  const double a = sched.alpha(39), s = sched.sigma(39), zt = a * 1.0 + s * 0.5;
  EXPECT_NEAR(consistency_loss(sched, l2, nets, b).item<double>(), without + 3.0 * lcm_f(39, zt, 0.5 * zt, a, s), 1e-5);
}

TEST(Consistency, OnlyTheStudentGetsAGradient) {
  const NoiseSchedule sched;
  torch::Tensor ws = torch::full({1}, 0.5, torch::requires_grad()), wt = torch::full({1}, 0.4, torch::requires_grad());
  ConsistencyNetworks nets;
  nets.teacher = [](const torch::Tensor& z, const torch::Tensor&, const std::vector<Branch>&) { return 0.1 * z; };
  nets.target = [&](const torch::Tensor& z, const torch::Tensor&) { return wt * z; };
  nets.student = [&](const torch::Tensor& z, const torch::Tensor&) { return ws * z; };
  ConsistencyBatch b;
  b.z0 = torch::ones({1, 1, 1, 1});
  b.eps = torch::zeros({1, 1, 1, 1});
  b.t = torch::tensor({500}, torch::kLong);
  b.w = torch::tensor({2.0f});
  b.mask = torch::ones({1, 1}, torch::kBool);
  consistency_loss(sched, DistillSettings(), nets, b).backward();
  ASSERT_TRUE(ws.grad().defined());
  EXPECT_NE(ws.grad().item<double>(), 0.0);
  EXPECT_FALSE(wt.grad().defined());
}

}  // namespace
}  // namespace effort
