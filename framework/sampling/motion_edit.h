#pragma once
// One edit of a given motion with what a user is shown about it (issue 25): the `effort edit`
// command and the motion service both call this, so the cut, the input's own effort and the
// untouched regions' distance are measured one way.
#include <functional>

#include "framework/sampling/run_sampler.h"

namespace effort {

/// An edit and its input, on the same frames (the input cut to the VAE's multiple).
struct EditOutcome {
  SampleRequest request;  // what the edit resolved to (scales of the input's own effort)
  Joints input;           // the input as its features give it back (canonical: at the origin, facing +Z)
  EffortTable input_effort;
  SampleResult edited;
  /// The joints of the regions neither named nor asked still, and their mean distance from the
  /// input in the edit and in the VAE's reconstruction (the floor an edit cannot go below).
  std::vector<int> untouched_joints;
  double untouched_m = 0, reconstruction_m = 0;
  /// Foot skating (plausibility's, m/frame) of the edit and of the reconstruction.
  double skate = 0, reconstruction_skate = 0;
};

/// Edits the motion `features` (T, 263 unnormalised) toward `r` (from RunSampler::resolve_edit of
/// that motion); `on_step` as for RunSampler::generate.
EditOutcome edit_motion(RunSampler& sampler, const SampleRequest& r, const NdArray& features, const EditOptions& e,
                        const std::function<bool(int, int)>& on_step = {});

}  // namespace effort
