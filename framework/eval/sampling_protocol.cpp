#include "framework/eval/sampling_protocol.h"

#include <algorithm>

#include "framework/core/error.h"
#include "framework/core/progress.h"

namespace effort {

EffortRequest protocol_request(const std::string& prompt, const ProtocolOptions& o, int seed) {
  EffortRequest q;
  q.prompt = prompt;
  q.frames = o.frames;
  q.steps = o.steps;
  q.seed = static_cast<uint64_t>(seed);
  q.effort_guidance = o.effort_guidance;
  q.effort_term = o.effort_term;
  // Protocols ask what the paper asks (S2's atypical arm, test clips' own effort): the range
  // guard is for users, and it must not change what a protocol measures.
  q.allow_extrapolation = true;
  return q;
}

void sample_all(RunSampler& sampler, const std::vector<SampleRequest>& requests, int batch, const std::string& label,
                const std::function<void(size_t, const SampleResult&)>& on_result) {
  const size_t step = static_cast<size_t>(std::max(1, batch));
  Progress progress(label, static_cast<long>(requests.size()), "motions");
  for (size_t b = 0; b < requests.size();) {
    // One pass shares steps and guidance: a batch is cut where they change.
    size_t e = b + 1;
    while (e < requests.size() && e < b + step && RunSampler::same_batch(requests[b], requests[e])) ++e;
    std::vector<SampleRequest> chunk(requests.begin() + static_cast<long>(b), requests.begin() + static_cast<long>(e));
    auto results = sampler.generate_batch(chunk);
    if (results.size() != chunk.size())
      throw Error(ErrorCode::kInternal, label,
                  "the sampler returned " + std::to_string(results.size()) + " results for " +
                      std::to_string(chunk.size()) + " requests");
    for (size_t k = 0; k < results.size(); ++k) {
      if (!results[k])
        throw Error(ErrorCode::kInternal, label, "the sampler returned no result for request " + std::to_string(b + k));
      on_result(b + k, *results[k]);
    }
    progress.advance(static_cast<long>(results.size()));
    b = e;
  }
  progress.finish();
}

}  // namespace effort
