#include "framework/model/attention.h"

#include <cmath>

#include "framework/core/error.h"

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

torch::Tensor MultiHeadAttentionImpl::forward(const torch::Tensor& q_in, const torch::Tensor& kv, const torch::Tensor& key_pad) {
  const int64_t n = q_in.size(0), lq = q_in.size(1), lk = kv.size(1), dh = dim_ / heads_;
  auto q = wq_(q_in).view({n, lq, heads_, dh}).transpose(1, 2);
  auto k = wk_(kv).view({n, lk, heads_, dh}).transpose(1, 2);
  auto v = wv_(kv).view({n, lk, heads_, dh}).transpose(1, 2);
  auto scores = torch::matmul(q, k.transpose(-2, -1)) / std::sqrt(static_cast<double>(dh));
  if (key_pad.defined()) {
    // A large negative instead of -inf keeps fully padded rows finite (they are masked later).
    scores = scores.masked_fill(key_pad.view({n, 1, 1, lk}), -1e9);
  }
  auto w = torch::softmax(scores, -1);
  if (attn_dropout_ > 0) w = torch::dropout(w, attn_dropout_, is_training());
  auto out = torch::matmul(w, v).transpose(1, 2).reshape({n, lq, dim_});
  return wo_(out);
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
