// The cost of the differentiable effort term, measured side by side in one run: the same request
// (prompt, seed, length, steps) sampled with the term and without it, for one region named and for
// every region named, in alternating rounds; the medians' ratio is what a user waits extra for
// control (issue 23's goal: at most 1.3x). Also prints each side's effort error, so a faster term
// can be checked to control as well.
// Usage: effort_term_bench RUN_DIR [--steps 50] [--frames 120] [--rounds 3] [--threads 2]
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <string>
#include <vector>

#include "bench/bench_main.h"
#include "bench/bench_results.h"
#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/sampling/run_sampler.h"

using namespace effort;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Mean |log(measured / requested)| over the metrics the request names: how far control landed.
double control_error(const SampleResult& r, const SampleRequest& q) {
  double sum = 0;
  int n = 0;
  for (size_t g = 0; g < r.measured.regions.size(); ++g)
    for (int m = 0; m < 2; ++m) {
      if (!q.steered[2 * g + static_cast<size_t>(m)]) continue;
      const double want = m ? r.requested.regions[g].collective : r.requested.regions[g].peak;
      const double got = m ? r.measured.regions[g].collective : r.measured.regions[g].peak;
      sum += std::abs(std::log((got + 1e-6) / (want + 1e-6)));
      ++n;
    }
  return n ? sum / n : 0;
}

}  // namespace

int run(int argc, char** argv) {
  std::map<std::string, int> flags{{"steps", 50}, {"frames", 120}, {"rounds", 3}, {"threads", 2}};
  if (!bench::start(argc, argv, "effort_term_bench RUN_DIR [--steps 50] [--frames 120] [--rounds 3] [--threads 2]",
                    flags))
    return 2;
  const int steps = flags["steps"], frames = flags["frames"], rounds = std::max(1, flags["rounds"]);
  torch::set_num_threads(std::max(1, flags["threads"]));
  log::set_level(log::Level::kWarn);
  RunSampler sampler(argv[1]);
  const auto& regions = sampler.regions().group_names;
  if (regions.empty()) throw Error(ErrorCode::kInvalidArgument, argv[1], "the run's skeleton has no effort regions");
  const std::string target =
      std::find(regions.begin(), regions.end(), "left_upper") != regions.end() ? "left_upper" : regions.front();
  std::printf("effort term cost on %s: %d frames, %d DDIM steps, %d torch threads, OPENBLAS_CORETYPE=%s\n", argv[1],
              frames, steps, torch::get_num_threads(),
              bench::machine_record()["openblas_coretype"].get<std::string>().c_str());
  struct Case {
    const char* name;
    size_t named;
  };
  for (const Case c : {Case{"one region named (x1.5)", 1}, Case{"every region named (one x1.5)", regions.size()}}) {
    EffortRequest base;
    base.prompt = "a person waves both hands";
    base.frames = frames;
    base.seed = 7;
    base.steps = steps;
    // The region the prompt moves (a waving arm) at 1.5x its typical effort; with every region
    // named, the others at their typical effort.
    base.regions.push_back({target, RegionTarget{1.5}});
    if (c.named > 1)
      for (const auto& name : regions)
        if (name != target) base.regions.push_back({name, RegionTarget{1.0}});
    EffortRequest with = base, without = base;
    with.effort_term = 1.0;
    without.effort_term = 0.0;
    const SampleRequest qw = resolve_request(with, sampler.limits(), sampler.normaliser());
    const SampleRequest qo = resolve_request(without, sampler.limits(), sampler.normaliser());
    sampler.generate(qo);  // warm-up
    std::vector<double> tw, to;
    double ew = 0, eo = 0;
    for (int r = 0; r < rounds; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      SampleResult a = sampler.generate(qw);
      auto t1 = std::chrono::steady_clock::now();
      SampleResult b = sampler.generate(qo);
      auto t2 = std::chrono::steady_clock::now();
      tw.push_back(std::chrono::duration<double>(t1 - t0).count());
      to.push_back(std::chrono::duration<double>(t2 - t1).count());
      ew = control_error(a, qw), eo = control_error(b, qw);
      std::printf("  %s, round %d: with the term %.3f s, without %.3f s\n", c.name, r + 1, tw.back(), to.back());
    }
    const double ratio = median(tw) / median(to);
    std::printf(
        "%s: with the term %.3f s, without %.3f s (medians of %d): ratio %.2f (goal <= 1.30); mean |log(measured / "
        "asked)| over the named metrics %.3f with the term, %.3f without\n",
        c.name, median(tw), median(to), rounds, ratio, ew, eo);
    const Json params = {{"run", argv[1]},   {"case", c.name}, {"regions_named", c.named},
                         {"frames", frames}, {"steps", steps}, {"rounds", rounds}};
    bench::record("effort_term_bench", "sampling with the effort term / without", ratio, "ratio", params);
    bench::record("effort_term_bench", "sampling with the effort term", median(tw), "s", params);
    bench::record("effort_term_bench", "sampling without the effort term", median(to), "s", params);
    bench::record("effort_term_bench", "control error with the effort term", ew, "mean |log ratio|", params);
    bench::record("effort_term_bench", "control error without the effort term", eo, "mean |log ratio|", params);
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "effort_term_bench: %s\n", e.what());
    return 1;
  }
}
