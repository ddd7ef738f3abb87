#include "framework/distributed/gradient_buckets.h"

#include <chrono>

namespace effort {

GradientBuckets::GradientBuckets(c10d::ProcessGroup& pg, std::vector<torch::Tensor> params, size_t bucket_bytes,
                                 OnError on_error, double& wait_seconds, std::chrono::milliseconds timeout)
    : pg_(pg),
      params_(std::move(params)),
      where_(params_.size()),
      got_(params_.size(), false),
      on_error_(std::move(on_error)),
      timeout_(timeout),
      wait_seconds_(wait_seconds) {
  // Backward reaches the last parameters first, so they fill the first bucket.
  size_t bytes = 0;
  for (size_t k = params_.size(); k-- > 0;) {
    const auto& p = params_[k];
    size_t sz = static_cast<size_t>(p.numel()) * p.element_size();
    if (buckets_.empty() || (bytes > 0 && bytes + sz > bucket_bytes)) {
      buckets_.emplace_back();
      bytes = 0;
    }
    Bucket& b = buckets_.back();
    int64_t off = b.offsets.empty() ? 0 : b.offsets.back() + params_[b.params.back()].numel();
    where_[k] = {buckets_.size() - 1, b.params.size()};
    b.params.push_back(k);
    b.offsets.push_back(off);
    bytes += sz;
  }
  for (auto& b : buckets_) {
    int64_t n = b.offsets.back() + params_[b.params.back()].numel();
    b.flat = torch::zeros({n}, params_[b.params.front()].options().requires_grad(false));
  }
  for (size_t k = 0; k < params_.size(); ++k)
    hooks_.push_back(params_[k].register_hook([this, k](torch::Tensor g) { on_grad(k, g); }));
}

GradientBuckets::~GradientBuckets() {
  for (size_t k = 0; k < params_.size(); ++k) params_[k].remove_hook(hooks_[k]);
}

void GradientBuckets::on_grad(size_t k, const torch::Tensor& grad) {
  // Autograd sums every use of a leaf before its hook runs, so a second call means a second
  // backward before finish(): its bucket may already be on the wire.
  if (got_[k])
    throw std::logic_error("gradient all-reduce: a parameter got two gradients in one step (one backward per step)");
  auto [bi, slot] = where_[k];
  Bucket& b = buckets_[bi];
  b.flat.narrow(0, b.offsets[slot], params_[k].numel()).copy_(grad.reshape(-1));
  got_[k] = true;
  ++b.ready;
  launch_in_order();
}

void GradientBuckets::launch_in_order() {
  while (next_launch_ < buckets_.size() && buckets_[next_launch_].ready == buckets_[next_launch_].params.size()) {
    std::vector<torch::Tensor> t{buckets_[next_launch_].flat};
    buckets_[next_launch_].work = pg_.allreduce(t);
    ++next_launch_;
  }
}

void GradientBuckets::finish() {
  // Which parameters took part in the loss on any rank: one without a gradient anywhere keeps
  // none, so that AdamW skips it as it would in a single process.
  std::vector<torch::Tensor> used{torch::zeros({static_cast<int64_t>(params_.size())})};
  {
    auto u = used[0].accessor<float, 1>();
    for (size_t k = 0; k < params_.size(); ++k) u[static_cast<int64_t>(k)] = got_[k] ? 1.f : 0.f;
  }
  // Parameters that took no part in this rank's loss contribute zeros.
  for (size_t k = 0; k < params_.size(); ++k) {
    if (got_[k]) continue;
    auto [bi, slot] = where_[k];
    buckets_[bi].flat.narrow(0, buckets_[bi].offsets[slot], params_[k].numel()).zero_();
    got_[k] = true;
    ++buckets_[bi].ready;
  }
  launch_in_order();
  // After every bucket: collectives must start in the same order on every rank.
  auto used_work = pg_.allreduce(used);
  auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + timeout_;
  auto left = [&] {
    return std::max(std::chrono::milliseconds(1),
                    std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
  };
  try {
    used_work->wait(left());
    for (auto& b : buckets_) b.work->wait(left());
  } catch (const std::exception& e) {
    on_error_("all-reduce of the gradients", e.what());
  }
  wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  torch::NoGradGuard ng;
  auto anywhere = used[0].accessor<float, 1>();
  for (auto& b : buckets_) {
    for (size_t slot = 0; slot < b.params.size(); ++slot) {
      auto& p = params_[b.params[slot]];
      if (anywhere[static_cast<int64_t>(b.params[slot])] == 0) {
        p.mutable_grad() = torch::Tensor();
        continue;
      }
      auto summed = b.flat.narrow(0, b.offsets[slot], p.numel()).view(p.sizes());
      if (p.grad().defined())
        p.mutable_grad().copy_(summed);
      else
        p.mutable_grad() = summed.clone();
    }
    b.ready = 0;
    b.work.reset();
  }
  std::fill(got_.begin(), got_.end(), false);
  next_launch_ = 0;
}

}  // namespace effort
