// The effort normaliser and the one request path every front end fills: validation with the
// field and range named, defaults, frame rounding before absolute targets are converted.
#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/motion/effort_request.h"
#include "tests/test_support.h"

namespace effort {
namespace {

EffortNormaliser two_regions() {
  return EffortNormaliser::from_yaml(
      "root: {peak: 0.01, collective_per_frame: 0.02}\nleft_upper: {peak: 0.04, collective_per_frame: 0.005}\n",
      "n.yaml");
}

// Which metrics a resolved request names, (peak, collective) per region.
std::vector<bool> named(const SampleRequest& r) {
  std::vector<bool> out;
  for (const auto& g : r.effort.regions) out.push_back(g.peak.named()), out.push_back(g.collective.named());
  return out;
}

TEST(EffortNormaliser, RelativeAndAbsoluteAreInverse) {
  EffortNormaliser n = two_regions();
  EffortTable t;
  t.frames = 11;  // 10 steps
  t.regions = {{"root", 0.02, 0.4}, {"left_upper", 0.01, 0.1}};
  auto rel = n.relative(t);
  ASSERT_EQ(rel.size(), 2u);
  EXPECT_FLOAT_EQ(rel[0].peak, 2.0f);        // 0.02 / 0.01
  EXPECT_FLOAT_EQ(rel[0].collective, 2.0f);  // 0.4 / (0.02 * 10)
  EXPECT_FLOAT_EQ(rel[1].peak, 0.25f);       // 0.01 / 0.04
  EXPECT_FLOAT_EQ(rel[1].collective, 2.0f);  // 0.1 / (0.005 * 10)
  EffortTable back = n.absolute(rel, 11);
  EXPECT_NEAR(back.regions[0].collective, 0.4, 1e-7);
  EXPECT_NEAR(back.regions[1].peak, 0.01, 1e-9);
  EXPECT_NEAR(n.mean_relative_peak(t), (2.0 + 0.25) / 2, 1e-12);
  EffortNormaliser again = EffortNormaliser::from_yaml(n.to_yaml(), "again");
  EXPECT_EQ(again.regions, n.regions);
  EXPECT_DOUBLE_EQ(again.collective_per_frame[1], 0.005);
}

TEST(EffortNormaliser, MalformedFilesAreNamed) {
  EXPECT_EQ(test::error_of([] { EffortNormaliser::from_yaml("", "n.yaml"); }),
            "n.yaml: effort normalisation lists no regions");
  EXPECT_EQ(test::error_of([] { EffortNormaliser::from_yaml("root: {peak: 0, collective_per_frame: 1}", "n.yaml"); }),
            "n.yaml: typical effort must be positive");
  EXPECT_TRUE(test::error_of([] {
                EffortNormaliser::from_yaml("root: [1", "n.yaml");
              }).rfind("n.yaml: malformed effort normalisation", 0) == 0);
}

TEST(EffortRequest, DefaultsScalesAndAbsoluteTargetsAfterRounding) {
  EffortNormaliser n = two_regions();
  RequestLimits lim;
  lim.default_steps = 20;
  lim.default_guidance = 2.5;
  EffortRequest q;
  q.prompt = "a person waves";
  SampleRequest r = resolve_request(q, lim, n);
  EXPECT_EQ(r.frames, 120);
  EXPECT_EQ(r.steps, 20);
  EXPECT_DOUBLE_EQ(r.guidance, 2.5);
  EXPECT_EQ(r.effort.values(), (std::vector<float>{1, 1, 1, 1}));
  EXPECT_EQ(named(r), (std::vector<bool>{false, false, false, false}));
  q.scale = 1.3;
  q.frames = 121;  // rounded up to 124: 123 steps of collective
  q.regions = {{"root", RegionTarget{0.0, {}, {}}}, {"left_upper", RegionTarget{{}, 0.03, 2.5}}};
  r = resolve_request(q, lim, n);
  EXPECT_EQ(r.frames, 124);
  EXPECT_FLOAT_EQ(r.effort.regions[0].peak.value, 0.0f);
  EXPECT_FLOAT_EQ(r.effort.regions[0].collective.value, 0.0f);
  EXPECT_FLOAT_EQ(r.effort.regions[1].peak.value, 0.75f);  // 0.03 / 0.04
  EXPECT_FLOAT_EQ(r.effort.regions[1].collective.value, static_cast<float>(2.5 / (0.005 * 123)));
  // Held still (0) is left to the model; the absolute targets are steered.
  EXPECT_EQ(named(r), (std::vector<bool>{false, false, true, true}));
  EXPECT_FLOAT_EQ(r.effort.scale, 1.3f);
  // What the request means for the motion generated is what was asked.
  EffortTable asked = n.absolute(r.effort, r.frames);
  EXPECT_NEAR(asked.regions[1].collective, 2.5, 1e-5);
  // Entries apply in order, each to the metrics it names: one metric given leaves the other as
  // it was (the overall scale, or an earlier entry's).
  q.regions = {{"left_upper", RegionTarget{{}, 0.06, {}}}};
  r = resolve_request(q, lim, n);
  EXPECT_FLOAT_EQ(r.effort.regions[1].peak.value, 1.5f);
  EXPECT_FLOAT_EQ(r.effort.regions[1].collective.value, 1.3f);
  // The effort term steers what was named: the peak, not the collective the global scale set.
  EXPECT_EQ(named(r), (std::vector<bool>{false, false, true, false}));
  q.regions = {{"left_upper", RegionTarget{2.0, {}, {}}}, {"left_upper", RegionTarget{{}, 0.06, {}}}};
  r = resolve_request(q, lim, n);
  EXPECT_FLOAT_EQ(r.effort.regions[1].peak.value, 1.5f);
  EXPECT_FLOAT_EQ(r.effort.regions[1].collective.value, 2.0f);
}

TEST(EffortAsk, ThePlainRequestKeepsTheStillRegionsAndPutsTheNamedAtTheOverallScale) {
  EffortNormaliser n = two_regions();
  EffortRequest q;
  q.prompt = "a person waves";
  q.scale = 1.3;
  // The still region comes first: the plain request's named metrics take the overall scale, not
  // the still region's 0.
  q.regions = {{"root", RegionTarget{0.0, {}, {}}}, {"left_upper", RegionTarget{{}, 0.06, {}}}};
  const SampleRequest r = resolve_request(q, RequestLimits{}, n);
  EXPECT_TRUE(r.effort.names_any());
  EXPECT_FALSE(r.effort.names_all());
  const EffortAsk plain = r.effort.plain();
  EXPECT_FALSE(plain.names_any());
  EXPECT_EQ(plain.values(), (std::vector<float>{0, 0, 1.3f, 1.3f}));
  EXPECT_EQ(plain.regions[0].peak.asked, Asked::kStill);
  EXPECT_EQ(plain.regions[1].peak.asked, Asked::kOverall);
  EXPECT_NEAR(r.effort.mean_peak(), (0 + 1.5) / 2, 1e-6);
  // The absolute table of the request is the normaliser's of its values.
  const EffortTable t = n.absolute(r.effort, r.frames);
  EXPECT_NEAR(t.regions[1].peak, 0.06, 1e-7);
  EXPECT_NEAR(t.regions[1].collective, 1.3 * 0.005 * 119, 1e-6);
}

TEST(EffortRequest, EveryBadFieldIsNamedWithItsRange) {
  EffortNormaliser n = two_regions();
  RequestLimits lim;
  auto err = [&](auto edit) {
    EffortRequest q;
    q.prompt = "x";
    edit(q);
    return test::error_of([&] { resolve_request(q, lim, n); });
  };
  EXPECT_EQ(err([](EffortRequest& q) { q.frames = 5000; }),
            "frames: 5000 is outside the allowed range [8, 1000] (0 = 120; rounded up to a multiple of 4)");
  EXPECT_EQ(err([](EffortRequest& q) { q.frames = -4; }).substr(0, 26), "frames: -4 is outside the ");
  EXPECT_EQ(err([](EffortRequest& q) { q.steps = 1001; }),
            "steps: 1001 is outside the allowed range [1, 1000] (0 = 50)");
  EXPECT_EQ(err([](EffortRequest& q) { q.guidance = std::nan(""); }),
            "guidance: nan is outside the allowed range [0, 100]");
  EXPECT_EQ(err([](EffortRequest& q) { q.effort_guidance = 21; }),
            "effort_guidance: 21 is outside the allowed range [0, 20]");
  EXPECT_EQ(err([](EffortRequest& q) { q.effort_term = 1.5; }), "effort_term: 1.5 is outside the allowed range [0, 1]");
  EXPECT_EQ(err([](EffortRequest& q) { q.scale = -0.5; }), "scale: -0.5 is outside the allowed range [0, 100]");
  EXPECT_EQ(err([](EffortRequest& q) { q.prompt = std::string(1001, 'a'); }),
            "prompt: 1001 bytes is over the limit of 1000");
  EXPECT_EQ(err([](EffortRequest& q) { q.prompt = "caf\xC3"; }), "prompt: is not valid UTF-8");
  EXPECT_EQ(err([](EffortRequest& q) {
              q.regions = {{"left_uper", RegionTarget{1.0, {}, {}}}};
            }),
            "regions: unknown region 'left_uper', did you mean 'left_upper'? (regions: root, left_upper)");
  EXPECT_EQ(err([](EffortRequest& q) {
              q.regions = {{"root", RegionTarget{1.0, 0.01, {}}}};
            }),
            "regions[root]: give a scale or absolute values, not both");
  EXPECT_EQ(err([](EffortRequest& q) {
              q.regions = {{"root", RegionTarget{}}};
            }),
            "regions[root]: no target given (a scale, or peak and/or collective)");
  EXPECT_EQ(err([](EffortRequest& q) {
              q.regions = {{"root", RegionTarget{{}, -0.01, {}}}};
            }),
            "regions[root].peak: -0.01 is outside the allowed range [0, 1]");
  EXPECT_EQ(err([](EffortRequest& q) {
              q.regions = {{"root", RegionTarget{{}, {}, std::numeric_limits<double>::infinity()}}};
            }).substr(0, 38),
            "regions[root].collective: inf is outsi");
}

// An effort no training motion came near is refused, naming the region, the value and the
// range, unless the request allows extrapolation; what each metric was asked as is recorded.
TEST(EffortRequest, TargetsBeyondTheTrainingRangeNeedExtrapolation) {
  EffortNormaliser n = two_regions();
  RequestLimits lim;
  lim.max_effort = EffortNormaliser::from_yaml(
      "root: {peak: 0.05, collective_per_frame: 0.04}\nleft_upper: {peak: 0.2, collective_per_frame: 0.01}\n",
      "r.yaml");
  EffortRequest q;
  q.prompt = "a person kicks";
  q.regions = {{"left_upper", RegionTarget{{}, 0.29, {}}}};  // under 1.5 x 0.2
  SampleRequest r = resolve_request(q, lim, n);
  EXPECT_EQ(r.effort.regions[0].peak.asked, Asked::kOverall);
  EXPECT_EQ(r.effort.regions[0].collective.asked, Asked::kOverall);
  EXPECT_EQ(r.effort.regions[1].peak.asked, Asked::kAbsolute);
  EXPECT_EQ(r.effort.regions[1].collective.asked, Asked::kOverall);
  q.regions = {{"left_upper", RegionTarget{{}, 1.0, {}}}};
  const std::string m = test::error_of([&] { resolve_request(q, lim, n); });
  EXPECT_TRUE(m.rfind("regions[left_upper].peak: 1 m/frame for left_upper's peak is beyond the run's training data (at "
                      "most 0.2 there; allowed up to 1.5x that, 0.3)",
                      0) == 0)
      << m;
  EXPECT_NE(m.find("allow_extrapolation"), std::string::npos) << m;
  q.allow_extrapolation = true;
  EXPECT_NEAR(resolve_request(q, lim, n).effort.regions[1].peak.value, 1.0 / 0.04, 1e-3);
  // A scale asks scale x typical: x100 of the root's typical 0.01 is past 1.5 x 0.05 too, and
  // the overall scale is checked on every region it sets.
  q.allow_extrapolation = false;
  q.regions = {{"root", RegionTarget{100.0, {}, {}}}};
  EXPECT_TRUE(test::error_of([&] { resolve_request(q, lim, n); }).rfind("regions[root].peak: ", 0) == 0);
  q.regions.clear();
  q.scale = 8;  // 8 x 0.01 = 0.08 > 0.075
  EXPECT_TRUE(test::error_of([&] { resolve_request(q, lim, n); }).rfind("scale: 0.08 m/frame for root's peak", 0) == 0);
  q.scale = 0;  // still is never beyond the range
  EXPECT_EQ(resolve_request(q, lim, n).effort.regions[0].peak.asked, Asked::kOverall);
  // A run without a recorded range is not checked.
  lim.max_effort = EffortNormaliser();
  q.scale = 50;
  EXPECT_NO_THROW(resolve_request(q, lim, n));
}

TEST(EffortRequest, Utf8) {
  EXPECT_TRUE(valid_utf8("a person waves \xE2\x9C\x8B"));
  EXPECT_TRUE(valid_utf8(""));
  EXPECT_FALSE(valid_utf8("\xC0\xAF"));          // overlong '/'
  EXPECT_FALSE(valid_utf8("\xED\xA0\x80"));      // a surrogate
  EXPECT_FALSE(valid_utf8("\xF4\x90\x80\x80"));  // past U+10FFFF
  EXPECT_FALSE(valid_utf8("\x80"));
}

}  // namespace
}  // namespace effort
