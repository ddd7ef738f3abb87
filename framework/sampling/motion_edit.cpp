#include "framework/sampling/motion_edit.h"

#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"

namespace effort {

EditOutcome edit_motion(RunSampler& sampler, const SampleRequest& resolved, const NdArray& features,
                        const EditOptions& e, const std::function<bool(int, int)>& on_step) {
  EditOutcome o;
  o.request = resolved;
  NdArray cut = features;
  cut.shape[0] = static_cast<size_t>(o.request.frames);
  cut.data.resize(static_cast<size_t>(o.request.frames) * hml::kFeatureDim);
  o.input = hml::recover_from_ric(cut);
  o.input_effort = compute_effort(o.input, sampler.regions());
  EditedMotion edit = sampler.edit_with_reconstruction(o.request, features, e, on_step);
  o.edited = std::move(edit.edited);
  const SampleResult& reconstruction = edit.reconstruction;
  const SampleRequest& r = o.request;
  std::vector<bool> untouched(sampler.regions().groups.size());
  for (size_t k = 0; k < untouched.size() && k < r.effort.size(); ++k)
    untouched[k] =
        r.effort.regions[k].peak.asked == Asked::kOverall && r.effort.regions[k].collective.asked == Asked::kOverall;
  o.untouched_joints = sampler.regions().joints_only_in(untouched);
  o.untouched_m = mean_joint_distance(o.edited.joints, o.input, o.untouched_joints);
  o.reconstruction_m = mean_joint_distance(reconstruction.joints, o.input, o.untouched_joints);
  o.skate = foot_skate(o.edited.joints, sampler.skeleton());
  o.reconstruction_skate = foot_skate(reconstruction.joints, sampler.skeleton());
  return o;
}

}  // namespace effort
