#include "framework/model/attention.h"

#include <cmath>

#include "framework/core/error.h"
#include "framework/model/batched_matmul.h"

namespace effort {

MultiHeadAttentionImpl::MultiHeadAttentionImpl(int64_t dim, int64_t heads, int64_t kv_dim, double attn_dropout)
    : heads_(heads), dim_(dim), attn_dropout_(attn_dropout) {
  if (heads < 1 || dim % heads != 0)
    throw Error("attention: dim " + std::to_string(dim) + " must be a multiple of heads " + std::to_string(heads));
  if (kv_dim <= 0) kv_dim = dim;
  wq_ = register_module("wq", torch::nn::Linear(dim, dim));
  wk_ = register_module("wk", torch::nn::Linear(kv_dim, dim));
  wv_ = register_module("wv", torch::nn::Linear(kv_dim, dim));
  wo_ = register_module("wo", torch::nn::Linear(dim, dim));
}

torch::Tensor MultiHeadAttentionImpl::forward(const torch::Tensor& q_in, const torch::Tensor& kv,
                                              const torch::Tensor& key_pad) {
  const int64_t n = q_in.size(0), lq = q_in.size(1), lk = kv.size(1), dh = dim_ / heads_;
  // The 1/sqrt(dh) of the scores is folded into the query projection (D x D values instead of
  // every score), and the projections that read the same input run as one matmul over the
  // concatenated weights; the parameters stay separate so checkpoints keep their layout.
  const double scale = 1.0 / std::sqrt(static_cast<double>(dh));
  torch::Tensor q, k, v;
  if (q_in.is_same(kv)) {
    auto w = torch::cat({wq_->weight * scale, wk_->weight, wv_->weight});
    auto b = torch::cat({wq_->bias * scale, wk_->bias, wv_->bias});
    // unbind, not indexing: its backward stacks the three gradients instead of zero-filling a
    // full-size buffer for each.
    auto qkv = torch::linear(q_in, w, b).view({n, lq, 3, heads_, dh}).permute({2, 0, 3, 1, 4}).unbind(0);
    q = qkv[0], k = qkv[1], v = qkv[2];
  } else {
    q = torch::linear(q_in, wq_->weight * scale, wq_->bias * scale).view({n, lq, heads_, dh}).transpose(1, 2);
    auto kvp = torch::linear(kv, torch::cat({wk_->weight, wv_->weight}), torch::cat({wk_->bias, wv_->bias}))
                   .view({n, lk, 2, heads_, dh})
                   .permute({2, 0, 3, 1, 4})
                   .unbind(0);
    k = kvp[0], v = kvp[1];
  }
  auto scores = batched_matmul(q, k.transpose(-2, -1));
  // In place: the matmul's backward needs q and k, not its output. A large negative instead of
  // -inf keeps fully padded rows finite (they are masked later).
  if (key_pad.defined()) scores.masked_fill_(key_pad.view({n, 1, 1, lk}), -1e9);
  auto w = torch::softmax(scores, -1);
  w = masked_dropout(w, attn_dropout_, is_training());
  auto out = batched_matmul(w, v).transpose(1, 2).reshape({n, lq, dim_});
  return wo_(out);
}

torch::Tensor masked_dropout(const torch::Tensor& x, double p, bool training) {
  if (!training || p <= 0) return x;
  if (p >= 1) return torch::zeros_like(x);
  // A uniform draw and a compare make the mask in about half the time of bernoulli_ here (no MKL
  // generator in Debian's build), and the kept values are scaled in the same pass.
  torch::Tensor keep;
  {
    torch::NoGradGuard ng;
    keep = (torch::rand_like(x) >= p).to(x.dtype()).mul_(1.0 / (1.0 - p));
  }
  return x * keep;
}

torch::Tensor sinusoidal_embedding(const torch::Tensor& positions, int64_t dim) {
  auto half = dim / 2;
  auto freqs = torch::exp(-std::log(10000.0) * torch::arange(half, torch::kFloat32) / half);
  auto args = positions.to(torch::kFloat32).unsqueeze(1) * freqs.unsqueeze(0);
  auto emb = torch::cat({torch::cos(args), torch::sin(args)}, 1);
  if (dim % 2) emb = torch::cat({emb, torch::zeros({emb.size(0), 1})}, 1);
  return emb;
}

}  // namespace effort
