// The effort term's reference pass inside one batch: shared references, batched results equal
// to each request alone, and a request stopped during the references never asked about again.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "framework/motion/effort_request.h"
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
  auto same = [](const Joints& a, const Joints& b) {
    if (a.frames != b.frames || a.joints != b.joints) return false;
    for (size_t i = 0; i < a.p.size(); ++i)
      if (std::abs(a.p[i].x - b.p[i].x) > 1e-4 || std::abs(a.p[i].y - b.p[i].y) > 1e-4 ||
          std::abs(a.p[i].z - b.p[i].z) > 1e-4)
        return false;
    return true;
  };
  std::vector<int> seen_steps;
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
  auto none = s.generate_batch(rs, [&](int, int, const std::vector<size_t>& active) {
    ++calls;
    return std::vector<bool>(active.size(), false);
  });
  EXPECT_EQ(calls, 1);
  for (const auto& r : none) EXPECT_FALSE(r);
}

}  // namespace
}  // namespace effort
