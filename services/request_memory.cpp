#include "services/request_memory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "framework/model/tensor_memory.h"
#include "framework/sampling/run_sampler.h"

namespace effort {
namespace {

/// Peak tensor bytes of one probe request of `frames` frames.
double probe(RunSampler& sampler, int frames, bool term) {
  const RequestLimits& lim = sampler.limits();
  EffortRequest q;
  q.frames = frames;
  q.steps = 1;  // the term acts at the last step whatever their number
  q.seed = 1;
  if (term) {
    q.effort_term = lim.max_effort_term;
    for (const auto& name : sampler.regions().group_names) q.regions.push_back({name, RegionTarget{1.2, {}, {}}});
  }
  const SampleRequest r = resolve_request(q, lim, sampler.normaliser());
  return static_cast<double>(peak_tensor_bytes([&] { sampler.generate_batch({r}); }));
}

RequestMemory::Line line_of(RunSampler& sampler, int short_frames, int long_frames, bool term) {
  const double a = probe(sampler, short_frames, term), b = probe(sampler, long_frames, term);
  RequestMemory::Line l;
  // Noise in the counts must not give a negative slope: the longer probe's mean then stands.
  l.per_frame = std::max((b - a) / (long_frames - short_frames), b / long_frames / 4);
  l.fixed = std::max(0.0, b - l.per_frame * long_frames);
  return l;
}

}  // namespace

RequestMemory RequestMemory::measure(RunSampler& sampler) {
  const RequestLimits& lim = sampler.limits();
  auto length = [&](int frames) {
    const int m = lim.frame_multiple;
    return std::clamp((frames + m - 1) / m * m, lim.min_frames, lim.max_frames);
  };
  const int short_frames = length(std::max(lim.min_frames, 32)), long_frames = length(short_frames * 4);
  if (long_frames <= short_frames) {
    const double plain = probe(sampler, short_frames, false), term = probe(sampler, short_frames, true);
    return RequestMemory({0, plain / short_frames}, {0, term / short_frames});
  }
  return RequestMemory(line_of(sampler, short_frames, long_frames, false),
                       line_of(sampler, short_frames, long_frames, true));
}

bool RequestMemory::uses_term(const SampleRequest& r) { return r.effort_term > 0 && r.effort.names_any(); }

int64_t RequestMemory::bytes(const SampleRequest& r) const {
  const Line& l = uses_term(r) ? term_ : plain_;
  return static_cast<int64_t>(std::ceil(l.fixed + l.per_frame * r.frames));
}

std::string megabytes(int64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

}  // namespace effort
