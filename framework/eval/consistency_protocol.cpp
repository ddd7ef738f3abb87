#include "framework/eval/consistency_protocol.h"

#include "framework/core/progress.h"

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
        EffortRequest q;
        q.prompt = prompts[p].text;
        q.frames = o.frames;
        q.steps = o.steps;
        q.seed = static_cast<uint64_t>(seed);
        q.scale = scale;
        jobs.push_back({p, scale, seed, resolve_request(q, sampler.limits(), sampler.normaliser())});
      }
  std::vector<std::vector<EvalSample>> samples(prompts.size());
  Progress progress("consistency", static_cast<long>(jobs.size()), "motions");
  for (size_t b = 0; b < jobs.size(); b += static_cast<size_t>(o.batch)) {
    std::vector<SampleRequest> batch;
    for (size_t k = b; k < std::min(jobs.size(), b + static_cast<size_t>(o.batch)); ++k) batch.push_back(jobs[k].request);
    auto results = sampler.generate_batch(batch);
    for (size_t k = 0; k < results.size(); ++k) {
      const Job& j = jobs[b + k];
      samples[j.prompt].push_back({j.scale, j.seed, results[k]->measured, laban_effort(results[k]->joints, 20.0)});
    }
    progress.advance(static_cast<long>(results.size()));
  }
  progress.finish();
  std::vector<PromptConsistency> per_prompt;
  for (size_t p = 0; p < prompts.size(); ++p) per_prompt.push_back(prompt_consistency(prompts[p], samples[p]));
  return summarise(std::move(per_prompt));
}

}  // namespace effort
