#pragma once
// Effort transfer (issue 25): a prompt's content generated with the effort of another motion,
// region by region. Absolute: each region's peak and per-frame collective effort are the
// source's. Relative: each region's effort over what the model's plain motion of the source's
// own caption has, times what the model's plain motion of the new prompt has, so that "twice as
// energetic an arm as a bow usually has" becomes "twice as energetic an arm as a wave usually has".
#include <functional>
#include <optional>
#include <string>

#include "framework/sampling/run_sampler.h"

namespace effort {

enum class TransferMode { kAbsolute, kRelative };

struct Transfer {
  EffortTable source;  // measured on the source motion
  /// Relative mode: the plain motions' effort (the same seed, steps and length as the result) of
  /// the source's caption and of the new prompt.
  std::optional<EffortTable> source_typical, target_typical;
  SampleRequest request;  // every region named, absolute targets at the request's length
};

/// The plain request a transfer generates at, resolved (every field of `base` checked; its
/// frames 0: the source's length cut to the VAE's multiple; its regions ignored): what a service
/// checks before it queues the transfer.
SampleRequest transfer_base(const RunSampler& sampler, const EffortRequest& base, const NdArray& source_features);

/// The request that carries `source_features`' (T, 263) effort onto `base.prompt`. `base`
/// states the prompt, seed, steps and guidance; its frames (0: the source's length, cut to the
/// VAE's multiple) and its regions (ignored: every region is named). Relative mode needs
/// `source_prompt` (the source motion's caption) and samples the two plain motions (`on_step`
/// as for RunSampler::generate, told the steps of each).
Transfer plan_transfer(RunSampler& sampler, const EffortRequest& base, const NdArray& source_features,
                       TransferMode mode, const std::string& source_prompt = "",
                       const std::function<bool(int, int)>& on_step = {});

}  // namespace effort
