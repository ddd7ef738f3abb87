#include "framework/diffusion/consistency.h"

#include <cmath>

#include "framework/core/error.h"

namespace effort {

namespace {
constexpr double kSigmaData = 0.5, kTimestepScaling = 10;
}  // namespace

ConsistencyScalings consistency_scalings(int t) {
  const double s = kTimestepScaling * t, d2 = kSigmaData * kSigmaData;
  return {d2 / (s * s + d2), s / std::sqrt(s * s + d2)};
}

torch::Tensor consistency_output(const NoiseSchedule& schedule, const torch::Tensor& z_t, const torch::Tensor& v,
                                 const torch::Tensor& t) {
  const int64_t b = z_t.size(0);
  std::vector<float> skip(static_cast<size_t>(b)), out(static_cast<size_t>(b));
  auto ta = t.to(torch::kLong).contiguous();
  const int64_t* tp = ta.data_ptr<int64_t>();
  for (int64_t i = 0; i < b; ++i) {
    const ConsistencyScalings c = consistency_scalings(static_cast<int>(tp[i]));
    skip[static_cast<size_t>(i)] = static_cast<float>(c.skip);
    out[static_cast<size_t>(i)] = static_cast<float>(c.out);
  }
  std::vector<int64_t> shape(static_cast<size_t>(z_t.dim()), 1);
  shape[0] = b;
  const auto c_skip = torch::tensor(skip).view(shape), c_out = torch::tensor(out).view(shape);
  return c_skip * z_t + c_out * schedule.x0_from_v(z_t, v, t);
}

std::vector<int> consistency_grid(int train_steps, int skip) {
  if (skip < 1 || skip > train_steps)
    throw Error(ErrorCode::kConfig, "distill.skip",
                std::to_string(skip) + " is outside [1, " + std::to_string(train_steps) + "] (diffusion.steps)");
  std::vector<int> grid;
  for (int t = skip - 1; t < train_steps; t += skip) grid.push_back(t);
  return grid;
}

std::vector<int> consistency_timesteps(int train_steps, int skip, int steps) {
  const std::vector<int> grid = consistency_grid(train_steps, skip);
  const int n = static_cast<int>(grid.size());
  if (steps < 1 || steps > n)
    throw Error(ErrorCode::kInvalidArgument, "steps",
                std::to_string(steps) + " is outside [1, " + std::to_string(n) + "] for a consistency sampler");
  const int stride = n / steps;
  std::vector<int> ts;
  for (int i = 0; i < steps; ++i) ts.push_back(grid[static_cast<size_t>(n - 1 - i * stride)]);
  return ts;
}

}  // namespace effort
