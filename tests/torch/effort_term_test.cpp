// The differentiable effort metrics against their double-precision reference on the real
// HumanML3D sample, and the effort term's step toward a requested effort.
#include <gtest/gtest.h>

#include <algorithm>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/model/effort_model.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"
#include "framework/sampling/differentiable_effort.h"
#include "framework/sampling/effort_term.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const Grouping& regions() { return SkeletonDef::builtin().effort_regions(); }

torch::Tensor tensor_of(const NdArray& a) {
  std::vector<int64_t> shape(a.shape.begin(), a.shape.end());
  return torch::tensor(std::vector<float>(a.data.begin(), a.data.end())).view(shape);
}

/// A small random skeleton VAE (16 channels, latent 8) in eval mode.
std::shared_ptr<MotionVae> small_vae(uint64_t seed, const std::string& padding = "zeros") {
  Config c = Config::parse("vae: {type: skeleton_vae, channels: 16, latent: 8, temporal_padding: " + padding + "}\n");
  validate_experiment(c);
  torch::manual_seed(seed);
  auto vae = build_vae(c);
  vae->eval();
  return vae;
}

TEST(DifferentiableEffort, JointsAndMetricsMatchTheReferenceOnRealFeatures) {
  NdArray f = read_npy(test::hml_sample() + "/new_joint_vecs/012314.npy");
  Joints expected = hml::recover_from_ric(f);
  auto got = joints_from_features(tensor_of(f));
  ASSERT_EQ(got.sizes(), (std::vector<int64_t>{expected.frames, 22, 3}));
  double worst = 0;
  auto a = got.accessor<float, 3>();
  for (int t = 0; t < expected.frames; ++t)
    for (int j = 0; j < 22; ++j) {
      const Vec3& e = expected.at(t, j);
      worst = std::max({worst, std::abs(a[t][j][0] - e.x), std::abs(a[t][j][1] - e.y), std::abs(a[t][j][2] - e.z)});
    }
  EXPECT_LT(worst, 1e-4);
  EffortTable ref = compute_effort(expected, regions());
  auto e = region_effort(got, regions());
  for (size_t k = 0; k < ref.regions.size(); ++k) {
    EXPECT_NEAR(e.peak[static_cast<int64_t>(k)].item<double>(), ref.regions[k].peak, 1e-4 * ref.regions[k].peak)
        << ref.regions[k].name;
    EXPECT_NEAR(e.collective[static_cast<int64_t>(k)].item<double>(), ref.regions[k].collective,
                1e-4 * ref.regions[k].collective)
        << ref.regions[k].name;
  }
}

TEST(DifferentiableEffort, GradientsStayFiniteWhereJointsStandStill) {
  auto j = torch::zeros({10, 22, 3}).requires_grad_(true);
  auto e = region_effort(j, regions());
  (e.peak.sum() + e.collective.sum()).backward();
  EXPECT_TRUE(torch::isfinite(j.grad()).all().item<bool>());
}

TEST(DifferentiableEffort, ASoftPeakKeepsTheValueAndSpreadsTheGradientOverTheFramesNearIt) {
  // The head (joint 15) alone moves: steps of 0.100, 0.098 and 0.050 m along x.
  auto j = torch::zeros({4, 22, 3});
  const float x[4] = {0, 0.100f, 0.198f, 0.248f};
  for (int t = 0; t < 4; ++t) j[t][15][0] = x[t];
  const int64_t head = static_cast<int64_t>(
      std::find(regions().group_names.begin(), regions().group_names.end(), "head") - regions().group_names.begin());
  const double per_joint = 1.0 / static_cast<double>(regions().groups[static_cast<size_t>(head)].size());
  auto grad_of_peak = [&](double softness) {
    auto z = j.clone().requires_grad_(true);
    auto e = region_effort(z, regions(), softness);
    EXPECT_NEAR(e.peak[head].item<double>(), 0.100 * per_joint, 1e-6) << "the value is the true peak";
    e.peak[head].backward();
    return z.grad().select(1, 15).select(1, 0);  // d peak / d x of the head over the frames
  };
  // The true max: only the largest step (frame 0 -> 1) has a gradient.
  auto hard = grad_of_peak(0);
  EXPECT_NEAR(hard[0].item<double>(), -per_joint, 1e-5);
  EXPECT_NEAR(hard[1].item<double>(), per_joint, 1e-5);
  EXPECT_NEAR(hard[2].item<double>(), 0, 1e-6);
  // Soft (temperature 5 % of the peak): the gradient is softmax-weighted over the steps. The step
  // 2 % below the peak gets e^-0.4 of its weight, the half-size one e^-10: weights 0.599, 0.401 and
  // 2.7e-5, read back from d/dx0 = -w0, d/dx1 = w0 - w1, d/dx3 = w2 (per joint of the region).
  auto soft = grad_of_peak(0.05);
  const double w0 = -soft[0].item<double>() / per_joint, w2 = soft[3].item<double>() / per_joint;
  const double w1 = w0 - soft[1].item<double>() / per_joint;
  EXPECT_NEAR(w0, 1 / (1 + std::exp(-0.4) + std::exp(-10.0)), 1e-3);
  EXPECT_NEAR(w1, std::exp(-0.4) / (1 + std::exp(-0.4) + std::exp(-10.0)), 1e-3);
  EXPECT_NEAR(w2, 4.5e-5 / 1.67, 1e-5);
  EXPECT_NEAR(w0 + w1 + w2, 1, 1e-5);
}

TEST(DifferentiableEffort, ABatchIsMeasuredRowByRow) {
  NdArray f = read_npy(test::hml_sample() + "/new_joint_vecs/012314.npy");
  auto one = tensor_of(f).narrow(0, 0, 40);
  auto two = tensor_of(f).narrow(0, 40, 40);
  auto batch = torch::stack({one, two});
  auto joints = joints_from_features(batch);
  ASSERT_EQ(joints.sizes(), (std::vector<int64_t>{2, 40, 22, 3}));
  EXPECT_TRUE(torch::allclose(joints[0], joints_from_features(one), 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(joints[1], joints_from_features(two), 1e-5, 1e-6));
  for (double softness : {0.0, 0.05}) {
    auto both = region_effort(joints, regions(), softness);
    for (int64_t i = 0; i < 2; ++i) {
      auto alone = region_effort(joints[i], regions(), softness);
      EXPECT_TRUE(torch::allclose(both.peak[i], alone.peak, 1e-5, 1e-7)) << "row " << i;
      EXPECT_TRUE(torch::allclose(both.collective[i], alone.collective, 1e-5, 1e-7)) << "row " << i;
    }
  }
}

std::vector<int> feet() {
  const SkeletonDef& sk = SkeletonDef::builtin();
  std::vector<int> f = sk.feet_left;
  f.insert(f.end(), sk.feet_right.begin(), sk.feet_right.end());
  return f;
}

TEST(DifferentiableEffort, FootSkateIsPlausibilitysAndItsGradientNeverLiftsAFoot) {
  NdArray f = read_npy(test::hml_sample() + "/new_joint_vecs/012314.npy");
  const double expected = foot_skate(hml::recover_from_ric(f), SkeletonDef::builtin());
  ASSERT_GT(expected, 1e-4) << "the sample's feet slide a little: a test of the weights, not of zero";
  auto j = joints_from_features(tensor_of(f)).unsqueeze(0).requires_grad_(true);
  auto s = foot_skate(j, feet());
  ASSERT_EQ(s.sizes(), (std::vector<int64_t>{1}));
  EXPECT_NEAR(s.item<double>(), expected, 1e-4 * expected);
  s.sum().backward();
  // The contact weights are constants: no gradient on any height, some on the feet's x and z.
  EXPECT_EQ(j.grad().select(3, 1).abs().max().item<double>(), 0.0);
  EXPECT_GT(j.grad().index_select(2, torch::tensor(std::vector<int64_t>{feet()[0]})).abs().max().item<double>(), 0.0);
  EXPECT_EQ(j.grad().select(2, 15).abs().max().item<double>(), 0.0) << "the head is no foot";
}

TEST(SkeletonVae, ItsDecoderVjpByHandEqualsAutogradForEveryCotangent) {
  for (const std::string padding : {"zeros", "replicate"}) {
    SCOPED_TRACE("temporal_padding " + padding);
    auto vae = small_vae(4, padding);
    auto z = torch::randn({2, 6, 7, 8});
    auto cotangents = torch::randn({3, 2, 24, 263});
    auto by_hand = vae->linearise_decoder(z);
    auto autograd = vae->MotionVae::linearise_decoder(z);
    {
      torch::NoGradGuard ng;
      EXPECT_TRUE(torch::allclose(by_hand.output, vae->decode(z), 1e-5, 1e-6));
    }
    auto a = by_hand.vjp(cotangents), b = autograd.vjp(cotangents);
    ASSERT_EQ(a.sizes(), (std::vector<int64_t>{3, 2, 6, 7, 8}));
    EXPECT_LT((a - b).abs().max().item<double>(), 1e-5 * b.abs().max().item<double>());
    // Each cotangent on its own: the batch of them mixes nothing.
    for (int64_t k = 0; k < 3; ++k) {
      auto zk = z.clone().requires_grad_(true);
      auto gk = torch::autograd::grad({vae->decode(zk)}, {zk}, {cotangents[k]})[0];
      EXPECT_LT((a[k] - gk).abs().max().item<double>(), 1e-5 * gk.abs().max().item<double>()) << "cotangent " << k;
    }
  }
}

EffortTable table_of(const torch::Tensor& peak, const torch::Tensor& collective) {
  EffortTable t;
  for (size_t k = 0; k < regions().groups.size(); ++k)
    t.regions.push_back({regions().group_names[k], peak[static_cast<int64_t>(k)].item<double>(),
                         collective[static_cast<int64_t>(k)].item<double>()});
  return t;
}

/// The per-region effort of one row of latents [1, T', G, C] as the VAE decodes it.
RegionEffortTensors decoded_effort(MotionVae& vae, const torch::Tensor& z, const NdArray& mean, const NdArray& std) {
  return region_effort(joints_from_features(vae.decode(z)[0] * tensor_of(std) + tensor_of(mean)), regions());
}

/// Three rows of x0 [3, 8, G, C] with their own effort as typical: row 0 (8 latent frames) steers
/// its left arm's peak, doubled; row 1 (6 frames) every region's collective, halved; row 2 nothing.
std::vector<EffortTerm::Row> three_rows(MotionVae& vae, const torch::Tensor& x0, const NdArray& mean,
                                        const NdArray& std) {
  std::vector<EffortTerm::Row> rows(3);
  const int left_upper = regions().index("left_upper");
  torch::NoGradGuard ng;
  for (int i = 0; i < 3; ++i) {
    rows[i].latent_frames = i == 1 ? 6 : 8;
    rows[i].steered.assign(7, {false, false});
    if (i == 0) rows[i].steered[left_upper].peak = true;
    if (i == 1)
      for (int k = 0; k < 7; ++k) rows[i].steered[k].collective = true;
    auto e = decoded_effort(vae, x0.narrow(0, i, 1).narrow(1, 0, rows[i].latent_frames), mean, std);
    rows[i].typical = table_of(e.peak, e.collective);
    auto peak = e.peak.clone(), collective = e.collective.clone();
    if (i == 0)
      peak[left_upper] *= 2;
    else
      collective *= 0.5;
    rows[i].target = table_of(peak, collective);
  }
  return rows;
}

// The two tests' case: a small VAE, random latents and three_rows' rows, with the term over them.
struct ThreeRowCase {
  std::shared_ptr<MotionVae> vae = small_vae(2);
  NdArray mean = read_npy(test::hml_sample() + "/Mean.npy"), std = read_npy(test::hml_sample() + "/Std.npy");
  torch::Tensor x0 = torch::randn({3, 8, 7, 8});
  std::vector<EffortTerm::Row> rows = three_rows(*vae, x0, mean, std);
  std::vector<const EffortTerm::Row*> ptrs = pointers(rows);
  EffortTerm term{*vae, mean, std, 1.0, regions(), 0.3};

  static std::vector<const EffortTerm::Row*> pointers(const std::vector<EffortTerm::Row>& rows) {
    std::vector<const EffortTerm::Row*> out;
    for (const auto& r : rows) out.push_back(&r);
    return out;
  }
};

TEST(EffortTerm, AStepMovesEachRowTowardItsOwnTargetAndLeavesPaddingAlone) {
  // Row 0 (8 latent frames) asks for its left arm's peak twice as high; row 1 (6 frames) for
  // every region's collective halved; row 2 names no metric, so it is not steered.
  ThreeRowCase c;
  auto& [vae, mean, std, x0, rows, ptrs, term] = c;
  auto before = term.errors(x0, ptrs);
  auto x1 = term.refine(x0, ptrs);
  auto after = term.errors(x1, ptrs);
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(before[i], 1e-3) << "row " << i;
    EXPECT_LT(after[i], 0.9 * before[i]) << "row " << i;
  }
  EXPECT_EQ(before[2], 0.0);
  EXPECT_TRUE(torch::equal(x1[2], x0[2]));
  EXPECT_TRUE(torch::equal(x1[1].narrow(0, 6, 2), x0[1].narrow(0, 6, 2)));
  EXPECT_FALSE(torch::equal(x1[1].narrow(0, 0, 6), x0[1].narrow(0, 0, 6)));
  EXPECT_TRUE(torch::equal(EffortTerm(*vae, mean, std, 1.0, regions(), 0.0).refine(x0, ptrs), x0));
  // The last DDIM step's iterations go on where one step stops: each removes more of the error.
  auto x3 = term.refine(x0, ptrs, 3);
  auto after3 = term.errors(x3, ptrs);
  for (int i = 0; i < 2; ++i) EXPECT_LT(after3[i], 0.9 * after[i]) << "row " << i;
  EXPECT_TRUE(torch::equal(x3[2], x0[2]));
}

TEST(EffortTerm, RowErrorsAreTheHandComputedLogErrorsWithAGradient) {
  // three_rows: typical = each row's own effort, so the floor is 5 % of it: row 0 asks for its
  // left arm's peak doubled, log(1.05 / 2.05)^2; row 1 (6 frames) every collective halved,
  // log(1.05 / 0.55)^2 each; row 2 names nothing.
  ThreeRowCase c;
  auto& [vae, mean, std, x0, rows, ptrs, term] = c;
  auto z = x0.clone().requires_grad_(true);
  auto e = term.row_errors(z, ptrs);
  ASSERT_EQ(e.size(0), 3);
  EXPECT_NEAR(e[0].item<double>(), std::pow(std::log(1.05 / 2.05), 2), 1e-4);
  EXPECT_NEAR(e[1].item<double>(), std::pow(std::log(1.05 / 0.55), 2), 1e-4);
  EXPECT_EQ(e[2].item<double>(), 0.0);
  const auto plain = term.errors(x0, ptrs);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(plain[static_cast<size_t>(i)], e[i].item<double>(), 1e-6) << i;
  e.sum().backward();
  EXPECT_GT(z.grad()[0].abs().sum().item<double>(), 0.0);
  EXPECT_GT(z.grad()[1].narrow(0, 0, 6).abs().sum().item<double>(), 0.0);
  EXPECT_EQ(z.grad()[1].narrow(0, 6, 2).abs().sum().item<double>(), 0.0);  // past row 1's length
  EXPECT_EQ(z.grad()[2].abs().sum().item<double>(), 0.0);
}

TEST(EffortTerm, RowsBatchedAndChunkedStepAsEachRowAlone) {
  auto vae = small_vae(6);
  const NdArray mean = read_npy(test::hml_sample() + "/Mean.npy"), std = read_npy(test::hml_sample() + "/Std.npy");
  // Six rows of one length, each steering its own metrics (the union is all 14, so four rows go
  // in a chunk and the six take two), every target off the row's own effort.
  const int n = 6;
  auto x0 = torch::randn({n, 8, 7, 8});
  std::vector<EffortTerm::Row> rows(n);
  std::vector<const EffortTerm::Row*> ptrs;
  for (int i = 0; i < n; ++i) {
    rows[i].latent_frames = 8;
    rows[i].steered.assign(7, {false, false});
    for (int k = 0; k < 14; ++k) rows[i].steered[k / 2][k % 2] = i == 0 || (k + i) % 3 == 0;
    torch::NoGradGuard ng;
    auto e = decoded_effort(*vae, x0.narrow(0, i, 1), mean, std);
    rows[i].typical = table_of(e.peak, e.collective);
    rows[i].target = table_of(e.peak * (1.2 + 0.1 * i), e.collective * (0.9 - 0.05 * i));
    ptrs.push_back(&rows[i]);
  }
  EffortTerm term(*vae, mean, std, 1.0, regions(), 0.5);
  for (int iterations : {1, 3}) {
    auto together = term.refine(x0, ptrs, iterations);
    for (int i = 0; i < n; ++i) {
      auto alone = term.refine(x0.narrow(0, i, 1), {ptrs[i]}, iterations)[0];
      EXPECT_LT((together[i] - alone).abs().max().item<double>(), 1e-4)
          << "row " << i << ", " << iterations << " iterations";
    }
  }
  // A row whose tables do not match the grouping is an error, not a read past its end.
  EffortTerm::Row bad = rows[1];
  bad.steered.resize(3);
  EXPECT_THROW(term.refine(x0.narrow(0, 0, 1), {&bad}), Error);
}

/// The foot skating [n] of latents [n, T', G, C] as the VAE decodes them.
torch::Tensor decoded_skate(MotionVae& vae, const torch::Tensor& z, const NdArray& mean, const NdArray& std) {
  torch::NoGradGuard ng;
  return foot_skate(joints_from_features(vae.decode(z) * tensor_of(std) + tensor_of(mean)), feet());
}

TEST(EffortTerm, ASkatingBoundLowersTheSkatingPastItAndIsNoResidualWithinIt) {
  auto vae = small_vae(3);
  const NdArray mean = read_npy(test::hml_sample() + "/Mean.npy"), std = read_npy(test::hml_sample() + "/Std.npy");
  auto one = torch::randn({1, 8, 7, 8});
  auto x0 = one.expand({3, 8, 7, 8}).contiguous();
  const double s0 = decoded_skate(*vae, one, mean, std).item<double>();
  ASSERT_GT(s0, 1e-4);
  // Three copies of one row asking its left arm's peak x1.5: without a bound, with one ten times
  // its skating (never reached: no residual, the same step), and with one at half of it.
  const int left_upper = regions().index("left_upper");
  std::vector<EffortTerm::Row> rows(3);
  std::vector<const EffortTerm::Row*> ptrs;
  for (int i = 0; i < 3; ++i) {
    rows[i].latent_frames = 8;
    rows[i].steered.assign(7, {false, false});
    rows[i].steered[left_upper].peak = true;
    torch::NoGradGuard ng;
    auto e = decoded_effort(*vae, one, mean, std);
    rows[i].typical = table_of(e.peak, e.collective);
    auto peak = e.peak.clone();
    peak[left_upper] *= 1.5;
    rows[i].target = table_of(peak, e.collective);
    ptrs.push_back(&rows[i]);
  }
  rows[1].skate_ceiling = 10 * s0, rows[2].skate_ceiling = 0.5 * s0;
  EXPECT_EQ(rows[0].steered_count(), 1);
  EXPECT_EQ(rows[2].steered_count(), 2);
  EffortTerm term(*vae, mean, std, 1.0, regions(), 0.5, 0, feet());
  const auto before = term.errors(x0, ptrs);
  EXPECT_NEAR(before[1], before[0] / 2, 1e-9) << "a bound within reach is a zero residual, counted";
  // log(1 / 0.5) with the 5 % floor on both sides.
  const double over = std::log((s0 + 0.025 * s0) / (0.5 * s0 + 0.025 * s0));
  EXPECT_NEAR(before[2], (before[0] + over * over) / 2, 1e-3 * before[2]);
  auto x1 = term.refine(x0, ptrs, 3);
  EXPECT_LT((x1[1] - x1[0]).abs().max().item<double>(), 1e-6);
  auto s1 = decoded_skate(*vae, x1, mean, std);
  EXPECT_LT(s1[2].item<double>(), 0.85 * s1[0].item<double>());
  const auto after = term.errors(x1, ptrs);
  EXPECT_LT(after[2], 0.5 * before[2]);
  // Without the skeleton's feet a bound is an internal error, not a silent no-op.
  EXPECT_THROW(EffortTerm(*vae, mean, std, 1.0, regions(), 0.5).refine(x0, ptrs), Error);
}

}  // namespace
}  // namespace effort
