#include "framework/eval/selectivity_protocol.h"

#include "framework/eval/sampling_protocol.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/region_tree.h"

namespace effort {

Selectivity run_selectivity(RunSampler& sampler, const std::vector<EvalPrompt>& prompts, const ProtocolOptions& o) {
  const std::vector<std::string>& regions = sampler.normaliser().regions;
  struct Job {
    size_t target;  // index into `groups`
    double scale;
    int seed;
  };
  std::vector<Job> jobs;
  std::vector<SampleRequest> requests;
  std::vector<std::pair<size_t, size_t>> groups;  // (prompt, region)
  for (size_t p = 0; p < prompts.size(); ++p)
    for (size_t g = 0; g < regions.size(); ++g) {
      groups.push_back({p, g});
      for (double scale : o.scales)
        for (int seed = 0; seed < o.seeds; ++seed) {
          EffortRequest q = protocol_request(prompts[p].text, o, seed);
          RegionTarget t;
          t.scale = scale;
          q.regions.push_back({regions[g], t});
          jobs.push_back({groups.size() - 1, scale, seed});
          requests.push_back(resolve_request(q, sampler.limits(), sampler.normaliser()));
        }
    }
  std::vector<std::vector<EvalSample>> samples(groups.size());
  std::vector<Plausibility> plausibility;
  sample_all(sampler, requests, o.batch, "selectivity", [&](size_t i, const SampleResult& r) {
    samples[jobs[i].target].push_back({jobs[i].scale, jobs[i].seed, r.measured, {}});
    plausibility.push_back(measure_plausibility(r.joints, sampler.skeleton()));
  });
  const SkeletonDef& sk = sampler.skeleton();
  const Grouping& grouping = sampler.regions();
  // Regions named otherwise than the skeleton's grouping: nothing is known to ride on anything.
  const auto carried =
      regions == grouping.group_names ? carried_regions(sk, grouping) : std::vector<std::vector<bool>>{};
  std::vector<SelectivityTarget> targets;
  for (size_t k = 0; k < groups.size(); ++k)
    targets.push_back(
        selectivity_target(prompts[groups[k].first], groups[k].second, samples[k],
                           groups[k].second < carried.size() ? carried[groups[k].second] : std::vector<bool>{}));
  Selectivity s = summarise_selectivity(std::move(targets));
  s.plausibility = mean_plausibility(plausibility);
  s.has_plausibility = true;
  return s;
}

}  // namespace effort
