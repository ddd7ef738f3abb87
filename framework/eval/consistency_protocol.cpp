#include "framework/eval/consistency_protocol.h"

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

}  // namespace effort
