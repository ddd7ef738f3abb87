#pragma once
// Multi-head attention shared by every attention sub-layer (one implementation of masks,
// scaling and attention dropout).
#include <torch/torch.h>

namespace effort {

/// Multi-head attention with separate query/key/value and output projections.
class MultiHeadAttentionImpl : public torch::nn::Module {
 public:
  MultiHeadAttentionImpl(int64_t dim, int64_t heads, int64_t kv_dim = 0, double attn_dropout = 0.0);
  /// q [N, Lq, D], kv [N, Lk, Dkv], key_pad [N, Lk] bool (true = ignore) or undefined.
  torch::Tensor forward(const torch::Tensor& q, const torch::Tensor& kv, const torch::Tensor& key_pad = {});

 private:
  int64_t heads_, dim_;
  double attn_dropout_;
  torch::nn::Linear wq_{nullptr}, wk_{nullptr}, wv_{nullptr}, wo_{nullptr};
};
TORCH_MODULE(MultiHeadAttention);

/// Inverted dropout (kept values scaled by 1/(1-p)); the identity when not training.
torch::Tensor masked_dropout(const torch::Tensor& x, double p, bool training);

/// Sinusoidal embedding of integer positions or timesteps: [N] -> [N, dim].
torch::Tensor sinusoidal_embedding(const torch::Tensor& positions, int64_t dim);

}  // namespace effort
