#pragma once
// The one generation loop of every evaluation protocol: requests sampled through the run's
// sampler a batch at a time (results do not depend on the batch size), with a progress line.
#include <functional>
#include <string>
#include <vector>

#include "framework/train/run_sampler.h"

namespace effort {

/// Calls `on_result(i, result)` for every request i, in order.
void sample_all(RunSampler& sampler, const std::vector<SampleRequest>& requests, int batch, const std::string& label,
                const std::function<void(size_t, const SampleResult&)>& on_result);

}  // namespace effort
