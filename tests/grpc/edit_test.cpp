// Editing a given motion (issue 25): strength 0 is the VAE's reconstruction, every group kept is
// the reconstruction at any strength, strength 1 without the term is the plain sample of the
// same request, scales are of the input's own effort, and bad edits are clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/motion/bvh.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/motion_file.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/retarget.h"
#include "framework/motion/speed_augment.h"
#include "framework/sampling/effort_transfer.h"
#include "framework/sampling/run_sampler.h"
#include "tests/grpc/tiny_run.h"
#include "tests/test_support.h"

namespace effort {
namespace {

NdArray sample_features(int frames) {
  MotionFile m = read_motion_file(test::hml_sample() + "/new_joint_vecs/012314.npy", SkeletonDef::builtin("smpl22"));
  m.features.shape[0] = static_cast<size_t>(frames);
  m.features.data.resize(static_cast<size_t>(frames) * hml::kFeatureDim);
  return m.features;
}

EffortRequest edit_request(const std::string& region, double scale, double term) {
  EffortRequest q;
  q.prompt = "a person walks forward";
  q.steps = 6;
  q.seed = 5;
  q.effort_term = term;
  if (!region.empty()) q.regions.push_back({region, RegionTarget{scale, {}, {}}});
  return q;
}

bool same(const Joints& a, const Joints& b, double tol) {
  if (a.frames != b.frames || a.joints != b.joints) return false;
  for (size_t i = 0; i < a.p.size(); ++i)
    if (std::abs(a.p[i].x - b.p[i].x) > tol || std::abs(a.p[i].y - b.p[i].y) > tol ||
        std::abs(a.p[i].z - b.p[i].z) > tol)
      return false;
  return true;
}

TEST(Edit, StrengthZeroAndEveryGroupKeptAreTheReconstruction) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(26);  // cut to 24, the VAE's multiple of 4
  const SampleRequest r = s.resolve_edit(edit_request("left_upper", 1.5, 1), f);
  EXPECT_EQ(r.frames, 24);
  NdArray cut = f;
  cut.shape[0] = 24;
  cut.data.resize(24 * hml::kFeatureDim);
  const SampleResult rec = s.reconstruct(cut);
  EXPECT_TRUE(same(s.edit(r, f, {0.0, false}).joints, rec.joints, 0)) << "strength 0 is not the reconstruction";
  // Nothing named and every group kept: the latents end as the input's, whatever the strength.
  const SampleRequest none = s.resolve_edit(edit_request("", 1, 1), f);
  EXPECT_TRUE(same(s.edit(none, f, {0.7, true}).joints, rec.joints, 1e-5));
  // One region named: the others' groups are held, so the result moves from the
  // reconstruction, and differs from the unheld edit.
  const Joints kept = s.edit(r, f, {0.7, true}).joints, free = s.edit(r, f, {0.7, false}).joints;
  EXPECT_FALSE(same(kept, rec.joints, 1e-4));
  EXPECT_FALSE(same(kept, free, 1e-4));
}

TEST(Edit, StrengthOneWithoutTheTermIsThePlainSampleOfTheSameRequest) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(24);
  const SampleRequest r = s.resolve_edit(edit_request("right_upper", 1.3, 0), f);
  EXPECT_TRUE(same(s.edit(r, f, {1.0, false}).joints, s.generate(r).joints, 1e-5));
}

TEST(Edit, ScalesAreOfTheInputsOwnEffort) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(24);
  const auto own = s.normaliser().relative(compute_effort(hml::recover_from_ric(f), s.regions()));
  const SampleRequest r = s.resolve_edit(edit_request("left_upper", 1.5, 1), f);
  const int k = s.regions().index("left_upper");
  for (size_t g = 0; g < r.effort.size(); ++g)
    for (int m = 0; m < 2; ++m) {
      const bool named = g == static_cast<size_t>(k);
      EXPECT_NEAR(r.effort.regions[g][m].value, (named ? 1.5 : 1.0) * own[g][m], 1e-5 * (1 + own[g][m])) << g;
      EXPECT_EQ(r.effort.regions[g][m].named(), named) << g;
    }
}

TEST(Edit, ARegionAskedStillIsLeftToTheModelNotHeldAtTheInput) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(24);
  EffortRequest q = edit_request("left_upper", 1.5, 1);
  q.regions.push_back({"right_upper", RegionTarget{0.0, {}, {}}});
  const SampleRequest r = s.resolve_edit(q, f);
  const int still = s.regions().index("right_upper"), named = s.regions().index("left_upper");
  EXPECT_EQ(r.effort.regions[still].peak.asked, Asked::kStill);
  EXPECT_FALSE(r.effort.regions[still].peak.named());
  const SampleResult e = s.edit(r, f, {0.6, false});
  EXPECT_EQ(e.asked[still].peak, Asked::kStill);
  EXPECT_EQ(e.requested.regions[still].peak, 0.0);
  EXPECT_EQ(e.asked[named].peak, Asked::kScale);
  // Every other region is held at the input's own effort.
  const EffortTable own = compute_effort(hml::recover_from_ric(f), s.regions());
  for (size_t k = 0; k < own.regions.size(); ++k) {
    if (static_cast<int>(k) == still || static_cast<int>(k) == named) continue;
    EXPECT_EQ(e.asked[k].peak, Asked::kHeld) << k;
    EXPECT_NEAR(e.requested.regions[k].peak, own.regions[k].peak, 1e-6 * (1 + own.regions[k].peak)) << k;
  }
}

// With the other groups kept, the regions that do not ride on the named one (for the spine: the
// root and the legs) are held at the reconstruction's effort, which is what their kept groups
// give; those that ride on it (the arms and the head) are neither held nor steered.
TEST(Edit, KeptGroupsHoldTheRegionsNotRidingOnTheNamedOneAtTheReconstruction) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(24);
  const SampleRequest r = s.resolve_edit(edit_request("spine", 1.5, 1), f);
  const SampleResult rec = s.reconstruct(f);
  const SampleResult e = s.edit(r, f, {0.6, true});
  const Grouping& g = s.regions();
  const EffortTable own = s.normaliser().absolute(r.effort, r.frames);
  for (const char* held : {"root", "left_lower", "right_lower"}) {
    const size_t k = static_cast<size_t>(g.index(held));
    EXPECT_EQ(e.asked[k].peak, Asked::kHeld) << held;
    EXPECT_NEAR(e.requested.regions[k].peak, rec.measured.regions[k].peak, 1e-6) << held;
    EXPECT_NEAR(e.requested.regions[k].collective, rec.measured.regions[k].collective, 1e-5) << held;
  }
  for (const char* rider : {"left_upper", "right_upper", "head"}) {
    const size_t k = static_cast<size_t>(g.index(rider));
    EXPECT_EQ(e.asked[k].peak, Asked::kHeld) << rider;  // its group is kept
    EXPECT_NEAR(e.requested.regions[k].peak, own.regions[k].peak, 1e-6) << rider;
    EXPECT_GT(std::abs(e.requested.regions[k].peak - rec.measured.regions[k].peak), 1e-6) << rider;
  }
  const size_t spine = static_cast<size_t>(g.index("spine"));
  EXPECT_EQ(e.asked[spine].peak, Asked::kScale);
}

TEST(Edit, ARootEditFreesTheLegsThatCarryItAndBoundsItsSkatingByTheReconstructions) {
  const NdArray f = sample_features(24);
  RunSampler s(test::tiny_served_run());
  const SampleRequest r = s.resolve_edit(edit_request("root", 1.5, 1), f);
  const SampleResult rec = s.reconstruct(f);
  const SampleResult e = s.edit(r, f, {0.6, true});
  const Grouping& g = s.regions();
  // The legs are free (not held), everything else kept.
  for (size_t k = 0; k < g.groups.size(); ++k) {
    const bool leg = g.group_names[k] == "left_lower" || g.group_names[k] == "right_lower";
    if (g.group_names[k] != "root") {
      EXPECT_EQ(e.asked[k].peak == Asked::kHeld, !leg) << g.group_names[k];
    }
  }
  // The bound off, the same edit skates more; on, it skates at most about as the reconstruction.
  RunSampler unbounded(test::tiny_served_run(), {"sampling.edit_skate_ceiling=0"});
  const SampleResult free = unbounded.edit(unbounded.resolve_edit(edit_request("root", 1.5, 1), f), f, {0.6, true});
  const double rs = foot_skate(rec.joints, s.skeleton()), bounded = foot_skate(e.joints, s.skeleton());
  EXPECT_LT(bounded, foot_skate(free.joints, s.skeleton()));
  EXPECT_LT(bounded, 1.1 * rs) << "reconstruction " << rs;
  // The bound is a checked setting.
  EXPECT_THROW(RunSampler(test::tiny_served_run(), {"sampling.edit_skate_ceiling=-1"}), Error);
}

TEST(Edit, OnASkeletonWithoutFeetARootEditKeepsTheLegsAndHasNoSkatingBound) {
  // The tiny run again, its skeleton file naming no feet (a skeleton may): nothing carries the
  // root over the ground and nothing can skate, so the edit runs as before the bound.
  test::TempDir dir;
  const std::string run = dir / "footless";
  std::filesystem::copy(test::tiny_served_run(), run, std::filesystem::copy_options::recursive);
  std::string yaml = read_file(run + "/skeleton.yaml");
  const std::string feet = "feet: {left: [7, 10], right: [8, 11]}";
  ASSERT_NE(yaml.find(feet), std::string::npos);
  yaml.replace(yaml.find(feet), feet.size(), "feet: {left: [], right: []}");
  write_file_atomic(run + "/skeleton.yaml", yaml);
  RunSampler s(run);
  const NdArray f = sample_features(24);
  const SampleResult e = s.edit(s.resolve_edit(edit_request("root", 1.5, 1), f), f, {0.6, true});
  const Grouping& g = s.regions();
  for (const char* leg : {"left_lower", "right_lower"})
    EXPECT_EQ(e.asked[static_cast<size_t>(g.index(leg))].peak, Asked::kHeld) << leg;
}

TEST(Edit, TheTrainingDataRangeIsCheckedOnTheScaledOwnEffort) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(24);
  const RequestLimits& lim = s.limits();
  const EffortNormaliser& norm = s.normaliser();
  ASSERT_EQ(lim.max_effort.regions, norm.regions) << "the tiny run has no effort_range.yaml";
  const auto own = norm.relative(compute_effort(hml::recover_from_ric(f), s.regions()));
  // A region and a scale where the two checks disagree: `scale` times the typical effort is past
  // the range and `scale` times the input's own is inside it, or the other way round.
  for (size_t g = 0; g < norm.regions.size(); ++g) {
    const double lp = lim.extrapolation_margin * lim.max_effort.peak[g] / norm.peak[g];
    const double lc = lim.extrapolation_margin * lim.max_effort.collective_per_frame[g] / norm.collective_per_frame[g];
    for (double scale = 1.05; scale < 90; scale *= 1.05) {
      const bool typical_ok = scale <= lp && scale <= lc;
      const bool own_ok = scale * own[g].peak <= lp && scale * own[g].collective <= lc;
      if (typical_ok == own_ok) continue;
      EffortRequest q = edit_request(norm.regions[g], scale, 0);
      if (own_ok) {
        EXPECT_NO_THROW(s.resolve_edit(q, f)) << norm.regions[g] << " x" << scale;
      } else {
        EXPECT_THROW(s.resolve_edit(q, f), Error) << norm.regions[g] << " x" << scale;
        q.allow_extrapolation = true;
        EXPECT_NO_THROW(s.resolve_edit(q, f));
      }
      return;
    }
  }
  FAIL() << "no region where its own effort and the typical one give different answers";
}

TEST(Edit, BadEditsAreClearErrors) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(24);
  const SampleRequest r = s.resolve_edit(edit_request("left_upper", 1.5, 0), f);
  auto message = [](const std::function<void()>& fn) {
    try {
      fn();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { s.edit(r, f, {1.5, false}); }).find("strength"), std::string::npos);
  EXPECT_NE(message([&] { s.edit(r, f, {std::nan(""), false}); }).find("strength"), std::string::npos);
  EXPECT_NE(message([&] { s.resolve_edit(edit_request("", 1, 0), sample_features(7)); }).find("an edit takes"),
            std::string::npos);
  NdArray wrong;
  wrong.shape = {24, 12};
  wrong.data.assign(24 * 12, 0.0);
  EXPECT_NE(message([&] { s.resolve_edit(edit_request("", 1, 0), wrong); }), "no error");
  test::TempDir d;
  EXPECT_NE(message([&] { read_motion_file(d / "none.npy", s.skeleton()); }).find("no such motion file"),
            std::string::npos);
  { std::ofstream(d / "m.txt") << "x"; }
  EXPECT_NE(message([&] { read_motion_file(d / "m.txt", s.skeleton()); }).find(".bvh"), std::string::npos);
  write_npy(d / "m.npy", wrong);
  EXPECT_NE(message([&] { read_motion_file(d / "m.npy", s.skeleton()); }), "no error");
  NdArray four;
  four.shape = {2, 2, 2, 2};
  four.data.assign(16, 0.0);
  write_npy(d / "m4.npy", four);
  EXPECT_NE(message([&] { read_motion_file(d / "m4.npy", s.skeleton()); }).find("expected features"),
            std::string::npos);
  // A BVH goes through the data pipeline's FK, retargeting and 20 fps resampling: the same
  // features (to float32 rounding) as the joints it gives, exported and read back.
  const std::string bvh = test::samples() + "/dataset-1_bow_old_001.bvh";
  MotionFile from_bvh = read_motion_file(bvh, s.skeleton());
  EXPECT_EQ(from_bvh.kind, "bvh");
  Bvh parsed = read_bvh(bvh);
  const Joints j = resample(bvh_to_skeleton(parsed, "bandai", s.skeleton()), parsed.fps(), kEffortFps);
  EXPECT_EQ(from_bvh.features.shape[0], static_cast<size_t>(j.frames - 1));
  write_npy(d / "j.npy", to_array(j));
  MotionFile from_joints = read_motion_file(d / "j.npy", s.skeleton());
  EXPECT_EQ(from_joints.kind, "joints");
  ASSERT_EQ(from_joints.features.data.size(), from_bvh.features.data.size());
  double worst = 0;  // the joints file holds float32
  for (size_t i = 0; i < from_bvh.features.data.size(); ++i)
    worst = std::max(worst, std::abs(from_joints.features.data[i] - from_bvh.features.data[i]));
  EXPECT_LT(worst, 1e-3);
  // A clip in a prepared layout brings its caption.
  EXPECT_FALSE(read_motion_file(test::hml_sample() + "/new_joint_vecs/012314.npy", s.skeleton()).caption);
}

TEST(Transfer, AbsoluteAsksTheSourcesEffortAndRelativeScalesItByThePlainMotions) {
  RunSampler s(test::tiny_served_run());
  const NdArray f = sample_features(24);
  const EffortTable source = compute_effort(hml::recover_from_ric(f), s.regions());
  EffortRequest base = edit_request("", 1, 0);
  base.prompt = "a person waves both hands";
  base.frames = 48;  // twice the source's length: the collective per frame is what transfers
  Transfer a = plan_transfer(s, base, f, TransferMode::kAbsolute);
  EXPECT_EQ(a.request.frames, 48);
  EXPECT_FALSE(a.source_typical);
  const EffortTable asked = s.normaliser().absolute(a.request.effort, a.request.frames);
  for (size_t k = 0; k < source.regions.size(); ++k) {
    EXPECT_TRUE(a.request.effort.regions[k].peak.named() && a.request.effort.regions[k].collective.named()) << k;
    EXPECT_NEAR(asked.regions[k].peak, source.regions[k].peak, 1e-5 * (1 + source.regions[k].peak)) << k;
    EXPECT_NEAR(asked.regions[k].collective, source.regions[k].collective * 47.0 / 23.0,
                1e-4 * (1 + source.regions[k].collective))
        << k;
  }
  // Relative: the source over its caption's plain motion, times the new prompt's plain motion.
  EXPECT_THROW(plan_transfer(s, base, f, TransferMode::kRelative), Error);
  Transfer r = plan_transfer(s, base, f, TransferMode::kRelative, "a person walks forward");
  ASSERT_TRUE(r.source_typical && r.target_typical);
  EffortRequest plain_src = base, plain_new = base;
  plain_src.prompt = "a person walks forward";
  const EffortTable st = s.generate(resolve_request(plain_src, s.limits(), s.normaliser())).measured;
  const EffortTable nt = s.generate(resolve_request(plain_new, s.limits(), s.normaliser())).measured;
  const EffortTable want = s.normaliser().absolute(r.request.effort, r.request.frames);
  for (size_t k = 0; k < source.regions.size(); ++k) {
    EXPECT_NEAR(r.source_typical->regions[k].peak, st.regions[k].peak, 1e-9) << k;
    const double expect = source.regions[k].peak / st.regions[k].peak * nt.regions[k].peak;
    EXPECT_NEAR(want.regions[k].peak, expect, 1e-4 * (1 + expect)) << k;
  }
  // A source too short to measure is refused.
  EXPECT_THROW(plan_transfer(s, base, sample_features(1), TransferMode::kAbsolute), Error);
}

}  // namespace
}  // namespace effort
