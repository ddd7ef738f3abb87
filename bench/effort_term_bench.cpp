// The cost of the differentiable effort term, measured side by side in one run: the same request
// (prompt, seed, length, steps) sampled with the term and without it, for one region named and for
// every region named, in alternating rounds; the medians' ratio is what a user waits extra for
// control (issue 23's goal: at most 1.3x). Also prints each side's effort error, so a faster term
// can be checked to control as well.
// Usage: effort_term_bench RUN_DIR [--steps 50] [--frames 120] [--rounds 3] [--threads 2] [--from-percent 50]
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
#include "framework/core/phase_timer.h"
#include "framework/sampling/run_sampler.h"

using namespace effort;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Mean |log(measured / requested)| over the metrics the request names (`named`), or over those
/// the term held at the reference motion's values: how far control landed.
double control_error(const SampleResult& r, const SampleRequest& q, bool named) {
  double sum = 0;
  int n = 0;
  for (size_t g = 0; g < r.measured.regions.size(); ++g)
    for (int m = 0; m < 2; ++m) {
      if (named ? !q.effort.regions[g][m].named() : (g >= r.asked.size() || r.asked[g][m] != Asked::kHeld)) continue;
      const double want = m ? r.requested.regions[g].collective : r.requested.regions[g].peak;
      const double got = m ? r.measured.regions[g].collective : r.measured.regions[g].peak;
      sum += std::abs(std::log((got + 1e-6) / (want + 1e-6)));
      ++n;
    }
  return n ? sum / n : 0;
}

}  // namespace

int run(int argc, char** argv) {
  std::map<std::string, int> flags{{"steps", 50}, {"frames", 120}, {"rounds", 3}, {"threads", 2}, {"from-percent", 50}};
  if (!bench::start(
          argc, argv,
          "effort_term_bench RUN_DIR [--steps 50] [--frames 120] [--rounds 3] [--threads 2] [--from-percent 50]",
          flags))
    return 2;
  const int steps = flags["steps"], frames = flags["frames"], rounds = std::max(1, flags["rounds"]);
  torch::set_num_threads(std::max(1, flags["threads"]));
  log::set_level(log::Level::kWarn);
  // The term from the first step (as before issue 23) beside the term from a later step.
  const double from = flags["from-percent"] / 100.0;
  RunSampler sampler(argv[1], {"sampling.effort_term_from=" + std::to_string(from)});
  RunSampler before(argv[1], {"sampling.effort_term_from=0"});
  const auto& regions = sampler.regions().group_names;
  if (regions.empty()) throw Error(ErrorCode::kInvalidArgument, argv[1], "the run's skeleton has no effort regions");
  const std::string target =
      std::find(regions.begin(), regions.end(), "left_upper") != regions.end() ? "left_upper" : regions.front();
  std::printf(
      "effort term cost on %s: %d frames, %d DDIM steps, %d torch threads, OPENBLAS_CORETYPE=%s; the term from %.0f "
      "%% of the steps on against from the first\n",
      argv[1], frames, steps, torch::get_num_threads(),
      bench::machine_record()["openblas_coretype"].get<std::string>().c_str(), 100 * from);
  struct Case {
    const char* name;
    size_t named;
  };
  struct Variant {
    const char* name;
    RunSampler* sampler;
    double term;
    bool remembered;  // the reference motion's effort kept from the request before
  };
  const Variant variants[] = {{"without the term", &sampler, 0.0, false},
                              {"with the term", &sampler, 1.0, false},
                              {"with the term from the first step", &before, 1.0, false},
                              {"with the term, reference remembered", &sampler, 1.0, true}};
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
    std::vector<SampleRequest> qs;
    for (const Variant& v : variants) {
      EffortRequest e = base;
      e.effort_term = v.term;
      qs.push_back(resolve_request(e, v.sampler->limits(), v.sampler->normaliser()));
    }
    sampler.generate(qs[0]);  // warm-up
    const size_t nv = std::size(variants);
    std::vector<std::vector<double>> times(nv);
    std::vector<double> named(nv), held(nv);
    for (int r = 0; r < rounds; ++r) {
      std::printf("  %s, round %d:", c.name, r + 1);
      for (size_t v = 0; v < nv; ++v) {
        if (c.named == regions.size() && variants[v].remembered) continue;  // no reference to remember
        if (!variants[v].remembered) variants[v].sampler->forget_references();
        auto t0 = std::chrono::steady_clock::now();
        SampleResult a = variants[v].sampler->generate(qs[v]);
        times[v].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        // Errors against the request with the term (its held values where it holds any).
        named[v] = control_error(a, qs[1], true), held[v] = control_error(a, qs[1], false);
        std::printf(" %s %.3f s;", variants[v].name, times[v].back());
      }
      std::printf("\n");
    }
    // One more of each with the term, timed by phase: where the term's time goes.
    for (size_t v : {size_t{1}, size_t{2}, size_t{0}}) {
      variants[v].sampler->forget_references();
      phases::reset();
      phases::enable(true);
      auto t0 = std::chrono::steady_clock::now();
      variants[v].sampler->generate(qs[v]);
      const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      phases::enable(false);
      std::printf("  profile, %s: %.3f s\n", variants[v].name, total);
      for (const auto& p : phases::totals()) {
        std::printf("    %-58s %8.3f s %5.1f %% %6ld calls\n", p.name.c_str(), p.seconds, 100 * p.seconds / total,
                    p.calls);
        const Json pp = {{"run", argv[1]},
                         {"case", c.name},
                         {"variant", variants[v].name},
                         {"phase", p.name},
                         {"calls", p.calls},
                         {"frames", frames},
                         {"steps", steps},
                         {"effort_term_from", v == 2 ? 0.0 : from},
                         {"reference_remembered", variants[v].remembered}};
        bench::record("effort_term_bench", "phase time of one request", p.seconds, "s", pp);
      }
    }
    const double base_time = median(times[0]);
    for (size_t v = 0; v < nv; ++v) {
      if (times[v].empty()) continue;
      const double ratio = median(times[v]) / base_time;
      std::printf(
          "%s, %s: %.3f s (median of %d), x%.2f the time without the term (goal <= 1.30 with it); mean "
          "|log(measured / asked)| %.3f over the named metrics, %.3f over the held ones\n",
          c.name, variants[v].name, median(times[v]), rounds, ratio, named[v], held[v]);
      const Json params = {{"run", argv[1]},
                           {"case", c.name},
                           {"variant", variants[v].name},
                           {"regions_named", c.named},
                           {"frames", frames},
                           {"steps", steps},
                           {"rounds", rounds},
                           {"effort_term_from", v == 2 ? 0.0 : from},
                           {"reference_remembered", variants[v].remembered}};
      if (v > 0) bench::record("effort_term_bench", "sampling time / without the term", ratio, "ratio", params);
      bench::record("effort_term_bench", "sampling time", median(times[v]), "s", params);
      bench::record("effort_term_bench", "control error, named metrics", named[v], "mean |log ratio|", params);
      bench::record("effort_term_bench", "control error, held metrics", held[v], "mean |log ratio|", params);
    }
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
