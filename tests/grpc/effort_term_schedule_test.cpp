// sampling.effort_term_from: the effort term starts after that fraction of the DDIM steps and
// always acts at the last; a trained run's sampling settings can be changed for one sampler only.
#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/core/phase_timer.h"
#include "framework/motion/effort_request.h"
#include "framework/sampling/run_sampler.h"
#include "tests/grpc/tiny_run.h"

namespace effort {
namespace {

// How many times the term stepped while sampling one request that names every region (so no
// reference pass) with `steps` DDIM steps.
long term_steps(RunSampler& s, int steps) {
  EffortRequest q;
  q.prompt = "a person waves both hands";
  q.frames = 24;
  q.steps = steps;
  q.seed = 7;
  q.effort_term = 1;
  for (const auto& name : s.regions().group_names) q.regions.push_back({name, RegionTarget{1.2, {}, {}}});
  const SampleRequest r = resolve_request(q, s.limits(), s.normaliser());
  phases::reset();
  phases::enable(true);
  s.generate(r);
  phases::enable(false);
  for (const auto& p : phases::totals())
    if (p.name == "effort term: one step") return p.calls;
  return 0;
}

TEST(EffortTermSchedule, StartsAfterTheGivenFractionOfStepsAndAlwaysActsAtTheLast) {
  const std::string run = test::tiny_served_run();
  // The last step has EffortTerm::kFinalIterations steps of the term; every other step one.
  const long last = 3;
  RunSampler every(run, {"sampling.effort_term_from=0"});
  EXPECT_EQ(term_steps(every, 8), 7 + last);
  RunSampler half(run, {"sampling.effort_term_from=0.5"});
  EXPECT_EQ(term_steps(half, 8), 3 + last);  // steps 5, 6, 7 and the last
  EXPECT_EQ(term_steps(half, 5), 2 + last);  // floor(2.5) = 2 steps without: 3, 4 and the last
  RunSampler end(run, {"sampling.effort_term_from=1"});
  EXPECT_EQ(term_steps(end, 8), last);
}

TEST(EffortTermSchedule, OnlySamplingSettingsInRangeCanBeChangedOnATrainedRun) {
  const std::string run = test::tiny_served_run();
  try {
    RunSampler s(run, {"denoiser.layers=9"});
    ADD_FAILURE() << "a model setting was changed on a trained run";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("only sampling.* settings"), std::string::npos) << e.what();
  }
  try {
    RunSampler s(run, {"sampling.effort_term_from=1.5"});
    ADD_FAILURE() << "an out-of-range value was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("effort_term_from"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace effort
