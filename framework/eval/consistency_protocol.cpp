#include "framework/eval/consistency_protocol.h"

#include <cstdio>
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/eval/protocol_command.h"
#include "framework/eval/trend_plot.h"

#include "framework/eval/sampling_protocol.h"

namespace effort {

Consistency run_consistency(RunSampler& sampler, const std::vector<EvalPrompt>& prompts, const ProtocolOptions& o) {
  struct Job {
    size_t prompt;
    double scale;
    int seed;
    SampleRequest request;
  };
  std::vector<Job> jobs;
  for (size_t p = 0; p < prompts.size(); ++p)
    for (double scale : o.scales)
      for (int seed = 0; seed < o.seeds; ++seed) {
        EffortRequest q = protocol_request(prompts[p].text, o, seed);
        q.scale = scale;
        jobs.push_back({p, scale, seed, resolve_request(q, sampler.limits(), sampler.normaliser())});
      }
  std::vector<std::vector<EvalSample>> samples(prompts.size());
  std::vector<SampleRequest> requests;
  for (const auto& j : jobs) requests.push_back(j.request);
  sample_all(sampler, requests, o.batch, "consistency", [&](size_t i, const SampleResult& r) {
    const Job& j = jobs[i];
    samples[j.prompt].push_back({j.scale, j.seed, r.measured, laban_effort(r.joints, kEffortFps)});
  });
  std::vector<PromptConsistency> per_prompt;
  for (size_t p = 0; p < prompts.size(); ++p) per_prompt.push_back(prompt_consistency(prompts[p], samples[p]));
  return summarise(std::move(per_prompt));
}

namespace {

Schema consistency_flags() {
  Schema s = sampling_protocol_flags(3);
  s.string("prompts", "experiments/eval/prompts.yaml", "the prompt file");
  s.boolean("no-plots", false, "write no trend plots");
  return s;
}

int run_consistency_command(const Args& args) {
  args.require("out");
  auto prompts = load_eval_prompts(args.text("prompts"));
  RunSampler sampler(args.require("run"), args.positional());
  ProtocolOptions o = protocol_options(args, sampler);
  log::info("consistency: ", prompts.size(), " prompts x ", o.scales.size(), " scales x ", o.seeds, " seeds, ",
            o.frames, " frames, ", sampler_text(sampler, o.steps), ", guidance ", sampler.limits().default_guidance);
  Consistency c = run_consistency(sampler, prompts, o);
  write_protocol_result(args, "consistency", c.to_json());
  if (!args.has("no-plots")) {
    auto files = write_trend_plots(c, args.require("out") + "/trends");
    log::info("wrote ", files.size(), " trend plot(s) to ", args.require("out"), "/trends/");
  }
  if (args.has("json")) return 0;
  std::printf("structural monotonicity (p < 0.05, rho > 0.5), %zu prompts x 7 regions:\n", c.prompts.size());
  std::printf("  seed-averaged points: peak %.1f %%, collective %.1f %%\n", c.peak_pct, c.collective_pct);
  std::printf("  all %d samples:       peak %.1f %%, collective %.1f %%\n", static_cast<int>(o.scales.size()) * o.seeds,
              c.peak_pct_all, c.collective_pct_all);
  std::printf("Laban monotonicity per prompt: weight %.1f %%, time %.1f %%, flow %.1f %%\n", c.weight_pct, c.time_pct,
              c.flow_pct);
  std::printf("%-30s %s\n", "prompt", "peak rho per region (root .. head)");
  for (const auto& p : c.prompts) {
    std::printf("%-30s", p.prompt.text.c_str());
    for (const auto& s : p.peak) std::printf(" %6.2f%s", s.rho, controlled(s) ? "*" : " ");
    std::printf("\n");
  }
  return 0;
}

}  // namespace

EFFORT_PROTOCOL_COMMAND(
    "consistency",
    "metric-to-motion consistency (paper IV-B): Spearman of every region's effort against the "
    "scale, and Laban monotonicity",
    "  Writes OUT/consistency.json and a trend plot per prompt, OUT/trends/NAME.png (paper Fig. 3).\n"
    "  --seeds N --steps N --frames N give a reduced version of the same protocol (defaults: the paper's).",
    consistency_flags(), run_consistency_command);

}  // namespace effort
