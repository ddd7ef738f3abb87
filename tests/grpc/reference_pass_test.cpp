// The effort term's reference pass inside one batch: shared references, batched results equal
// to each request alone, and a request stopped during the references never asked about again;
// references remembered from earlier requests, and the cache that remembers them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

#include "framework/core/phase_timer.h"
#include "framework/motion/effort_request.h"
#include "framework/sampling/reference_cache.h"
#include "framework/sampling/run_sampler.h"
#include "tests/grpc/tiny_run.h"

namespace effort {
namespace {

SampleRequest request(RunSampler& s, const std::string& region, double scale) {
  EffortRequest q;
  q.prompt = "a person waves both hands";
  q.frames = 24;
  q.steps = 4;
  q.seed = 7;
  q.effort_term = 1;
  if (!region.empty()) q.regions.push_back({region, RegionTarget{scale, {}, {}}});
  return resolve_request(q, s.limits(), s.normaliser());
}

TEST(ReferencePass, BatchedEqualsAloneAndAStoppedRequestIsNotAskedAgain) {
  RunSampler s(test::tiny_served_run());
  // Two requests share one reference (same prompt, seed, length and scale); one names nothing.
  std::vector<SampleRequest> rs = {request(s, "left_upper", 1.5), request(s, "left_upper", 0.5), request(s, "", 1)};
  std::vector<Joints> single;
  for (const auto& r : rs) single.push_back(s.generate(r).joints);
  // Half a millimetre: a batch sums its products in another order than one row alone, and the
  // term's Gauss-Newton solves carry that rounding on (1.6e-4 m at most on the tiny run of the
  // VAE with replicated edges; 1e-6 m without the term).
  auto same = [](const Joints& a, const Joints& b) {
    if (a.frames != b.frames || a.joints != b.joints) return false;
    for (size_t i = 0; i < a.p.size(); ++i)
      if (std::abs(a.p[i].x - b.p[i].x) > 5e-4 || std::abs(a.p[i].y - b.p[i].y) > 5e-4 ||
          std::abs(a.p[i].z - b.p[i].z) > 5e-4)
        return false;
    return true;
  };
  std::vector<int> seen_steps;
  s.forget_references();  // the two passes (the references are remembered from the requests alone)
  auto all = s.generate_batch(rs, [&](int step, int steps, const std::vector<size_t>& active) {
    EXPECT_EQ(steps, 4);
    seen_steps.push_back(step);
    return std::vector<bool>(active.size(), true);
  });
  for (size_t i = 0; i < rs.size(); ++i) {
    ASSERT_TRUE(all[i]) << i;
    EXPECT_TRUE(same(all[i]->joints, single[i])) << "request " << i << " batched differs from alone";
  }
  // Progress is scaled to the request's own 4 steps over both passes and never goes back.
  EXPECT_TRUE(std::is_sorted(seen_steps.begin(), seen_steps.end()));
  EXPECT_EQ(seen_steps.back(), 4);
  // Request 0 is stopped at its first report, during the references: it gets no result and is
  // never asked about again; the others are as before.
  std::set<size_t> asked_after;
  bool stopped = false;
  s.forget_references();
  auto part = s.generate_batch(rs, [&](int, int, const std::vector<size_t>& active) {
    std::vector<bool> keep(active.size(), true);
    for (size_t j = 0; j < active.size(); ++j) {
      if (active[j] != 0) continue;
      if (stopped) asked_after.insert(active[j]);
      keep[j] = false;
      stopped = true;
    }
    return keep;
  });
  EXPECT_TRUE(stopped);
  EXPECT_TRUE(asked_after.empty());
  EXPECT_FALSE(part[0]);
  for (size_t i = 1; i < rs.size(); ++i) {
    ASSERT_TRUE(part[i]) << i;
    EXPECT_TRUE(same(part[i]->joints, single[i])) << i;
  }
  // Every request stopped at once: nothing is sampled past the references, and no result.
  int calls = 0;
  s.forget_references();
  auto none = s.generate_batch(rs, [&](int, int, const std::vector<size_t>& active) {
    ++calls;
    return std::vector<bool>(active.size(), false);
  });
  EXPECT_EQ(calls, 1);
  for (const auto& r : none) EXPECT_FALSE(r);
}

bool same_joints(const Joints& a, const Joints& b) {
  if (a.frames != b.frames || a.joints != b.joints) return false;
  for (size_t i = 0; i < a.p.size(); ++i)
    if (a.p[i].x != b.p[i].x || a.p[i].y != b.p[i].y || a.p[i].z != b.p[i].z) return false;
  return true;
}

// Phases recorded while `f` runs.
template <typename F>
std::vector<std::string> phases_of(F&& f) {
  phases::reset();
  phases::enable(true);
  f();
  phases::enable(false);
  std::vector<std::string> names;
  for (const auto& p : phases::totals()) names.push_back(p.name);
  return names;
}

bool has_reference_pass(const std::vector<std::string>& names) {
  for (const auto& n : names)
    if (n.rfind("reference pass", 0) == 0) return true;
  return false;
}

TEST(ReferencePass, APlainMotionSampledBeforeIsTheReferenceAndIsNotSampledAgain) {
  RunSampler s(test::tiny_served_run());
  const SampleRequest region = request(s, "left_upper", 1.5), plain = request(s, "", 1);
  // Alone, from nothing: the reference is sampled (one pass of its own).
  SampleResult fresh;
  EXPECT_TRUE(has_reference_pass(phases_of([&] { fresh = s.generate(region); })));
  // Remembered from that request: no reference pass, and the very same motion.
  SampleResult again;
  EXPECT_FALSE(has_reference_pass(phases_of([&] { again = s.generate(region); })));
  EXPECT_TRUE(same_joints(again.joints, fresh.joints));
  // Remembered from the plain motion a user sampled first (the studio: a prompt, then a slider):
  // the held values are that motion's own effort, and the result is the one sampled from nothing.
  s.forget_references();
  SampleResult p = s.generate(plain);
  SampleResult after_plain;
  EXPECT_FALSE(has_reference_pass(phases_of([&] { after_plain = s.generate(region); })));
  EXPECT_TRUE(same_joints(after_plain.joints, fresh.joints));
  for (size_t g = 0; g < after_plain.asked.size(); ++g)
    for (int m = 0; m < 2; ++m) {
      if (after_plain.asked[g][m] != Asked::kHeld) continue;
      const RegionEffort& want = after_plain.requested.regions[g];
      const RegionEffort& plain_effort = p.measured.regions[g];
      EXPECT_EQ(m ? want.collective : want.peak, m ? plain_effort.collective : plain_effort.peak) << g << " " << m;
    }
  // Another seed is another plain motion: sampled again.
  SampleRequest other = region;
  other.seed = 8;
  EXPECT_TRUE(has_reference_pass(phases_of([&] { s.generate(other); })));
}

TEST(ReferenceCache, KeysOnEveryInputOfThePlainMotionAndDropsTheLeastRecentlyUsed) {
  ReferenceCache cache(2);
  SampleRequest a;
  a.prompt = "a person walks";
  a.effort = EffortAsk::overall(1, 1);
  EffortTable ta, tb, tc;
  ta.regions = {{"root", 0.1, 1.0}};
  tb.regions = {{"root", 0.2, 2.0}};
  tc.regions = {{"root", 0.3, 3.0}};
  cache.put(a, ta);
  ASSERT_TRUE(cache.find(a));
  EXPECT_EQ(cache.find(a)->regions[0].peak, 0.1);
  // Any input that changes the motion is another key, down to the last bit of a float.
  for (auto change : std::vector<std::function<void(SampleRequest&)>>{
           [](SampleRequest& r) { r.prompt += " "; }, [](SampleRequest& r) { r.seed = 1; },
           [](SampleRequest& r) { r.frames += 4; }, [](SampleRequest& r) { r.steps = 49; },
           [](SampleRequest& r) { r.guidance = 7.5000001; }, [](SampleRequest& r) { r.effort_guidance = 1; },
           [](SampleRequest& r) { r.effort.regions[0].collective.value = std::nextafter(1.0f, 2.0f); }}) {
    SampleRequest b = a;
    change(b);
    EXPECT_FALSE(cache.find(b));
  }
  // The effort term's weight does not change a motion that steers nothing.
  SampleRequest w = a;
  w.effort_term = 1;
  EXPECT_TRUE(cache.find(w));
  EXPECT_TRUE(is_plain(a));
  SampleRequest steered = a;
  steered.effort.regions[0].collective.asked = Asked::kScale;
  EXPECT_FALSE(is_plain(steered));
  // Capacity 2: b then c push out the least recently used, which is a only if it was not used since.
  SampleRequest b = a, c = a;
  b.seed = 2, c.seed = 3;
  cache.put(b, tb);
  EXPECT_TRUE(cache.find(a));  // a is now the most recently used
  cache.put(c, tc);
  EXPECT_TRUE(cache.find(a));
  EXPECT_FALSE(cache.find(b));
  EXPECT_EQ(cache.find(c)->regions[0].collective, 3.0);
  EXPECT_EQ(cache.size(), 2u);
  cache.clear();
  EXPECT_EQ(cache.size(), 0u);
  EXPECT_FALSE(cache.find(a));
}

}  // namespace
}  // namespace effort
