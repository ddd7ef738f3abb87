#pragma once
// The one generation loop of every evaluation protocol: requests sampled through the run's
// sampler a batch at a time (results do not depend on the batch size), with a progress line.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "framework/core/command_args.h"
#include "framework/data/dataset.h"
#include "framework/sampling/run_sampler.h"

namespace effort {

/// What the sampling protocols share: seeds per point, DDIM steps, length, scales.
struct ProtocolOptions {
  int seeds = 3;
  int steps = 50;  // DDIM steps (the paper's 50)
  int frames = 120;
  int batch = 8;                          // requests sampled together (results do not depend on it)
  std::optional<double> effort_guidance;  // w_e of every request; unset: the run's sampling.effort_guidance
  std::optional<double> effort_term;      // the effort term's weight; unset: the run's sampling.effort_term
  std::vector<double> scales = {0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3};
};

/// The flags of sampling_protocol_flags (framework/eval/protocol_command.h) as options, checked
/// against the run's limits (a flag the protocol does not declare keeps its default).
ProtocolOptions protocol_options(const Args& args, const RunSampler& sampler);

/// The steps a protocol samples `sampler`'s run at: --steps where given (within the run's
/// range), else the flag's default (the paper's 50) or the most the run takes where fewer (a
/// distilled student's few).
int protocol_steps(const Args& args, const RunSampler& sampler);

/// "DDIM 50", or "consistency 4" for a distilled student: what a protocol's log line says it samples with.
std::string sampler_text(const RunSampler& sampler, int steps);

/// A request of `prompt` at the protocol's length and steps with `seed`; effort left typical.
EffortRequest protocol_request(const std::string& prompt, const ProtocolOptions& options, int seed);

/// The clips of a split a protocol scores: the dataset of the run's data (or `data_root`) at
/// `split`, speed-augmented or not, without region-warped copies, and the indices of its clips
/// with a caption and a usable length, every one or `limit` of them evenly spaced (the same
/// ones every time). An Error where none is usable.
struct ProtocolClips {
  std::unique_ptr<Dataset> data;
  std::vector<size_t> picked;
};
ProtocolClips protocol_clips(const RunSampler& sampler, const std::string& split, bool augmented,
                             const std::string& data_root, int limit, const std::string& label);

/// A clip's features cut to the length a protocol generates and measures it at: a multiple of the
/// VAE's downsampling, at most the run's longest request.
NdArray protocol_clip_features(const MotionItem& clip, const RequestLimits& limits);

/// Calls `on_result(i, result)` for every request i, in order.
void sample_all(RunSampler& sampler, const std::vector<SampleRequest>& requests, int batch, const std::string& label,
                const std::function<void(size_t, const SampleResult&)>& on_result);

}  // namespace effort
