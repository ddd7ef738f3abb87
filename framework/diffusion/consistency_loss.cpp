#include "framework/diffusion/consistency_loss.h"

#include "framework/diffusion/consistency.h"

namespace effort {

torch::Tensor consistency_loss(const NoiseSchedule& schedule, const DistillSettings& s, const ConsistencyNetworks& nets,
                               const ConsistencyBatch& b) {
  const torch::Tensor z_t = schedule.add_noise(b.z0, b.eps, b.t);
  torch::Tensor target;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor v = guided_velocity(nets.teacher, z_t, b.t, b.w);
    const torch::Tensor t_lo = (b.t - s.skip).clamp_min(0);
    torch::Tensor x0 = schedule.x0_from_v(z_t, v, b.t);
    if (nets.refine_x0) x0 = nets.refine_x0(x0, b.t);
    const torch::Tensor z_lo = schedule.add_noise(x0, schedule.eps_from_v(z_t, v, b.t), t_lo);
    target = consistency_output(schedule, z_lo, nets.target(z_lo, t_lo), t_lo);
  }
  const torch::Tensor online = consistency_output(schedule, z_t, nets.student(z_t, b.t), b.t);
  const torch::Tensor d = online - target;
  const torch::Tensor dist = s.loss == "l2" ? d.square() : torch::sqrt(d.square() + s.huber_c * s.huber_c) - s.huber_c;
  std::vector<int64_t> shape(static_cast<size_t>(d.dim()), 1);
  shape[0] = b.mask.size(0);
  shape[1] = b.mask.size(1);
  const torch::Tensor loss = (dist * b.mask.to(dist.dtype()).view(shape)).sum() / b.normaliser;
  return nets.penalty ? loss + nets.penalty(online) : loss;
}

}  // namespace effort
