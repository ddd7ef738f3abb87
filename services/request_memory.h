#pragma once
// What a request costs in memory on the served run, so that the host can refuse one that would
// not fit (RESOURCE_EXHAUSTED) and fill a batch only as far as the limit. Measured at load, by
// sampling probe requests through the run's own sampler with every tensor allocation counted:
// the figure follows the model's size and the effort term's cost without a constant per model.
#include <cstdint>
#include <string>

#include "framework/motion/effort_request.h"

namespace effort {

class RunSampler;

/// Tensor memory of one request as a line in its length: fixed + per_frame * frames, one line
/// for plain sampling and one for sampling under the effort term (which keeps the decoder's
/// activations for a backward pass per step). The DDIM step count does not enter: steps run one
/// after another and free what they used.
class RequestMemory {
 public:
  struct Line {
    double fixed = 0, per_frame = 0;  // bytes
  };
  /// Samples four 1-step probe requests (two lengths, with and without the term; the term's
  /// steering every metric, its most expensive case).
  static RequestMemory measure(RunSampler& sampler);
  RequestMemory(Line plain, Line term) : plain_(plain), term_(term) {}
  /// Whether `r` is sampled under the effort term (it has a weight and names some metric).
  static bool uses_term(const SampleRequest& r);
  /// The estimated tensor bytes of sampling `r`.
  int64_t bytes(const SampleRequest& r) const;
  const Line& plain() const { return plain_; }
  const Line& term() const { return term_; }

 private:
  Line plain_, term_;
};

/// "512 MB" style, for messages.
std::string megabytes(int64_t bytes);

}  // namespace effort
