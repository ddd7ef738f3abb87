// SALAD-style skeleton-aware VAE (kind "vae"): per-joint embedding of the HumanML3D features,
// skeleto-temporal residual blocks (graph mixing over the joint adjacency + temporal conv,
// kernel 3, as one GEMM on the channels-last layout: framework/model/temporal_conv.h), pooling 22 -> 12 -> 7 joints and
// T -> T/4 frames, a Gaussian latent per group, and a mirrored decoder.
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/model/conditions.h"
#include "framework/model/temporal_conv.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"

namespace effort {
namespace {

/// Row-normalised adjacency with self loops, [J, J].
torch::Tensor normalised_adjacency(const std::vector<std::vector<int>>& neighbours) {
  const int64_t j = static_cast<int64_t>(neighbours.size());
  auto a = torch::eye(j);
  for (int64_t i = 0; i < j; ++i)
    for (int k : neighbours[i]) a[i][k] = 1;
  return a / a.sum(1, true);
}

/// Mean pooling matrix [out, in] from member lists.
torch::Tensor pooling_matrix(const std::vector<std::vector<int>>& members, int64_t in) {
  auto p = torch::zeros({static_cast<int64_t>(members.size()), in});
  for (size_t o = 0; o < members.size(); ++o)
    for (int i : members[o]) p[o][i] = 1.0 / members[o].size();
  return p;
}

/// Nodes adjacent after pooling: any member of one touches (or is) a member of the other.
std::vector<std::vector<int>> pooled_neighbours(const std::vector<std::vector<int>>& members,
                                                const std::vector<std::vector<int>>& lower) {
  std::vector<std::vector<int>> out(members.size());
  for (size_t a = 0; a < members.size(); ++a)
    for (size_t b = 0; b < members.size(); ++b) {
      if (a == b) continue;
      bool touch = false;
      for (int x : members[a])
        for (int y : members[b]) {
          if (x == y) touch = true;
          for (int z : lower[x]) touch = touch || z == y;
        }
      if (touch) out[a].push_back(static_cast<int>(b));
    }
  return out;
}

/// Graph mixing + temporal convolution with a residual connection, on [B, T, J, C].
class SkeletoTemporalBlockImpl : public torch::nn::Module {
 public:
  SkeletoTemporalBlockImpl(int64_t channels, torch::Tensor adjacency, TemporalPadding padding) : padding_(padding) {
    adj_ = register_buffer("adjacency", adjacency);
    mix_ = register_module("mix", torch::nn::Linear(2 * channels, channels));
    conv_ = register_module("conv", torch::nn::Conv1d(torch::nn::Conv1dOptions(channels, channels, 3).padding(1)));
  }
  /// leaky_relu's slope at each pre-activation of one forward pass: what its VJP needs.
  struct Slopes {
    torch::Tensor mix, conv;
  };
  torch::Tensor forward(const torch::Tensor& x, Slopes* keep = nullptr) {
    auto neighbours = torch::einsum("kj,btjc->btkc", {adj_, x});
    auto a = mix_(torch::cat({x, neighbours}, -1));
    auto v = temporal_conv(torch::leaky_relu(a, 0.2), conv_->weight, conv_->bias, padding_);
    if (keep) keep->mix = slope(a), keep->conv = slope(v);
    return x + torch::leaky_relu(v, 0.2);
  }
  /// The gradient at the input for cotangents g [R, B, T, J, C] of the output, the forward pass
  /// that left `s` shared by all R.
  torch::Tensor vjp(const torch::Tensor& g, const Slopes& s) const {
    const int64_t c = g.size(4);
    auto gm = torch::matmul(temporal_conv_vjp(g * s.conv, conv_->weight, padding_) * s.mix,
                            mix_->weight);  // [R, B, T, J, 2C]
    return g + gm.narrow(-1, 0, c) + torch::einsum("kj,rbtkc->rbtjc", {adj_, gm.narrow(-1, c, c)});
  }

 private:
  static torch::Tensor slope(const torch::Tensor& pre) { return torch::where(pre > 0, 1.0f, 0.2f); }
  torch::Tensor adj_;
  TemporalPadding padding_;
  torch::nn::Linear mix_{nullptr};
  torch::nn::Conv1d conv_{nullptr};
};
TORCH_MODULE(SkeletoTemporalBlock);

class SkeletonVae : public MotionVae {
 public:
  static Schema schema() {
    return Schema()
        .integer("channels", 32, 4, 1024, "hidden channels per joint")
        .integer("latent", 32, 1, 1024, "latent channels per group")
        .number("kl_weight", 0.02, 0, 10, "weight of the KL term")
        .number("aux_weight", 0.5, 0, 10, "weight of the extra position and velocity terms")
        .number("displacement_weight", 0, 0, 100,
                "weight of an L1 term on the frame-to-frame change of the root-relative joint positions")
        .string("skeleton", "smpl22", "skeleton definition (vae_pooling levels)")
        .string("temporal_padding", "zeros",
                "what the temporal convolutions see beyond a motion's ends: zeros, or its edge frames repeated",
                {"zeros", "replicate"});
  }

  explicit SkeletonVae(const ConfigNode& n)
      : c_(n.get_int("channels")),
        latent_(n.get_int("latent")),
        kl_(n.get_double("kl_weight")),
        aux_(n.get_double("aux_weight")),
        displacement_(n.get_double("displacement_weight")),
        padding_(n.get_string("temporal_padding") == "replicate" ? TemporalPadding::kReplicate
                                                                 : TemporalPadding::kZeros) {
    const SkeletonDef& sk = SkeletonDef::builtin(n.get_string("skeleton"));
    if (sk.pool_level1.empty() || sk.pool_level2.empty())
      throw Error(ErrorCode::kConfig, n.where("skeleton"), "skeleton '" + sk.name + "' has no vae_pooling levels");
    joints_ = sk.num_joints();
    build_feature_index(sk);
    std::vector<std::vector<int>> adj0(joints_);
    for (int j = 1; j < joints_; ++j) {
      adj0[j].push_back(sk.parents[j]);
      adj0[sk.parents[j]].push_back(j);
    }
    auto adj1 = pooled_neighbours(sk.pool_level1, adj0);
    auto adj2 = pooled_neighbours(sk.pool_level2, adj1);
    n1_ = static_cast<int64_t>(sk.pool_level1.size());
    groups_ = static_cast<int64_t>(sk.pool_level2.size());
    p1_ = register_buffer("pool1", pooling_matrix(sk.pool_level1, joints_));
    p2_ = register_buffer("pool2", pooling_matrix(sk.pool_level2, n1_));
    // Unpooling copies a node's value back to its members (averaged where members are shared).
    auto u1 = (p1_ > 0).to(torch::kFloat32).t();
    u1_ = register_buffer("unpool1", u1 / u1.sum(1, true).clamp_min(1));
    auto u2 = (p2_ > 0).to(torch::kFloat32).t();
    u2_ = register_buffer("unpool2", u2 / u2.sum(1, true).clamp_min(1));

    in_w_ = register_parameter("in_weight",
                               torch::randn({joints_, kJointIn, c_}) / std::sqrt(static_cast<double>(kJointIn)));
    in_b_ = register_parameter("in_bias", torch::zeros({joints_, c_}));
    enc0_ = register_module("enc0", SkeletoTemporalBlock(c_, normalised_adjacency(adj0), padding_));
    enc1_ = register_module("enc1", SkeletoTemporalBlock(c_, normalised_adjacency(adj1), padding_));
    enc2_ = register_module("enc2", SkeletoTemporalBlock(c_, normalised_adjacency(adj2), padding_));
    to_latent_ = register_module("to_latent", torch::nn::Linear(c_, 2 * latent_));
    from_latent_ = register_module("from_latent", torch::nn::Linear(latent_, c_));
    dec2_ = register_module("dec2", SkeletoTemporalBlock(c_, normalised_adjacency(adj2), padding_));
    dec1_ = register_module("dec1", SkeletoTemporalBlock(c_, normalised_adjacency(adj1), padding_));
    dec0_ = register_module("dec0", SkeletoTemporalBlock(c_, normalised_adjacency(adj0), padding_));
    out_w_ =
        register_parameter("out_weight", torch::randn({joints_, c_, kJointIn}) / std::sqrt(static_cast<double>(c_)));
    out_b_ = register_parameter("out_bias", torch::zeros({joints_, kJointIn}));
  }

  Encoded encode(const torch::Tensor& f) override {
    check(f);
    auto x = gather_joints(f);                                     // [B, T, 22, 13]
    auto h = torch::einsum("btji,jic->btjc", {x, in_w_}) + in_b_;  // [B, T, 22, C]
    h = enc0_(h);
    h = pool_time(torch::einsum("kj,btjc->btkc", {p1_, h}));  // [B, T/2, 12, C]
    h = enc1_(h);
    h = pool_time(torch::einsum("kj,btjc->btkc", {p2_, h}));  // [B, T/4, 7, C]
    h = enc2_(h);
    auto ml = to_latent_(h);
    return {ml.narrow(-1, 0, latent_), ml.narrow(-1, latent_, latent_)};
  }

  torch::Tensor decode(const torch::Tensor& z) override { return decode_keeping(z, nullptr); }

  // One forward pass keeping each block's slopes, and a backward pass by hand for all the
  // cotangents at once: the effort term's Jacobian without R copies of the forward pass.
  DecoderLinearisation linearise_decoder(const torch::Tensor& z) override {
    torch::NoGradGuard ng;
    auto saved = std::make_shared<DecoderSlopes>();
    DecoderLinearisation out;
    out.output = decode_keeping(z, saved.get());
    out.vjp = [this, saved](const torch::Tensor& g) {
      torch::NoGradGuard ng2;
      const int64_t r = g.size(0), b = g.size(1), t = g.size(2);
      auto gy = gather_joints(g.reshape({r * b, t, g.size(3)})).view({r, b, t, joints_, kJointIn});
      auto gh = dec0_->vjp(torch::einsum("rbtji,jci->rbtjc", {gy, out_w_}), saved->s0);
      // Unpooling repeated each frame twice and spread each node over its members.
      auto unpool = [](const torch::Tensor& x, const torch::Tensor& u) {
        auto pairs = x.view({x.size(0), x.size(1), x.size(2) / 2, 2, x.size(3), x.size(4)}).sum(3);
        return torch::einsum("kj,rbtkc->rbtjc", {u, pairs});
      };
      gh = dec1_->vjp(unpool(gh, u1_), saved->s1);
      gh = dec2_->vjp(unpool(gh, u2_), saved->s2);
      return torch::matmul(gh, from_latent_->weight);  // [R, B, T/4, G, latent]
    };
    return out;
  }

  torch::Tensor loss(const torch::Tensor& f, const torch::Tensor& mask, std::map<std::string, double>* parts,
                     BatchTotals totals) override {
    // A row shorter than the batch reaches the convolutions followed by the batcher's padding
    // (zeros: the mean pose) rather than its own edge repeated, as at sampling time, where a
    // motion is decoded at its own length. Only valid frames are scored.
    auto enc = encode(f);
    // Sampled latents while training; the mean in eval mode, so validation losses are repeatable.
    auto z = is_training() ? enc.mean + torch::exp(0.5 * enc.logvar) * torch::randn_like(enc.mean) : enc.mean;
    auto rec = decode(z);
    auto m = mask.unsqueeze(-1).to(f.dtype());
    const double frames = totals.frames > 0 ? static_cast<double>(totals.frames) : m.sum().item<double>();
    const double rows = totals.rows > 0 ? static_cast<double>(totals.rows) : static_cast<double>(f.size(0));
    auto l1 = torch::smooth_l1_loss(rec, f, torch::Reduction::None);
    auto recon = (l1 * m).sum() / std::max(1.0, frames * static_cast<double>(f.size(-1)));
    hml::Layout L{joints_};
    auto slice_loss = [&](int64_t a, int64_t b) {
      auto s = l1.narrow(-1, a, b - a);
      return (s * m).sum() / std::max(1.0, frames * static_cast<double>(b - a));
    };
    auto aux = slice_loss(L.ric(), L.rot()) + slice_loss(L.vel(), L.feet());
    // Effort is measured on frame-to-frame joint displacement, which a per-frame loss leaves free to
    // jitter (a still leg reconstructed at several times its own peak); plain L1, because the
    // smooth L1 above is quadratic, nearly flat, at these errors' size. Frame pairs are counted
    // over the global batch (its frames less one per row), as the other terms count frames.
    torch::Tensor displacement = torch::zeros({}, f.options());
    if (displacement_ > 0 && f.size(1) > 1) {
      const int64_t T = f.size(1), width = L.rot() - L.ric();
      auto step = [&](const torch::Tensor& x) {
        auto p = x.narrow(-1, L.ric(), width);
        return p.narrow(1, 1, T - 1) - p.narrow(1, 0, T - 1);
      };
      auto pairs = m.narrow(1, 1, T - 1) * m.narrow(1, 0, T - 1);
      displacement =
          ((step(rec) - step(f)).abs() * pairs).sum() / std::max(1.0, (frames - rows) * static_cast<double>(width));
    }
    // The mean over every latent of the whole batch (padding included, as before sharding).
    const double per_row = static_cast<double>(enc.mean.numel()) / static_cast<double>(std::max<int64_t>(1, f.size(0)));
    auto kl = -0.5 * (1 + enc.logvar - enc.mean.pow(2) - enc.logvar.exp()).sum() / std::max(1.0, rows * per_row);
    if (parts) {
      (*parts)["recon"] = recon.item<double>();
      (*parts)["aux"] = aux.item<double>();
      (*parts)["kl"] = kl.item<double>();
      if (displacement_ > 0) (*parts)["displacement"] = displacement.item<double>();
    }
    return recon + aux_ * aux + kl_ * kl + displacement_ * displacement;
  }

  int64_t latent_channels() const override { return latent_; }
  int64_t latent_groups() const override { return groups_; }
  int64_t downsample() const override { return 4; }

 private:
  static constexpr int64_t kJointIn = 13;  // 3 positions + 6 rotation + 3 velocity + 1 contact

  /// The decoder blocks' slopes of one forward pass (what linearise_decoder's VJP needs).
  struct DecoderSlopes {
    SkeletoTemporalBlockImpl::Slopes s2, s1, s0;
  };
  /// The decoder; with `keep`, each block's slopes are kept in it.
  torch::Tensor decode_keeping(const torch::Tensor& z, DecoderSlopes* keep) {
    auto h = dec2_->forward(from_latent_(z), keep ? &keep->s2 : nullptr);  // [B, T/4, 7, C]
    h = torch::einsum("kj,btjc->btkc", {u2_, h}).repeat_interleave(2, 1);  // [B, T/2, 12, C]
    h = dec1_->forward(h, keep ? &keep->s1 : nullptr);
    h = torch::einsum("kj,btjc->btkc", {u1_, h}).repeat_interleave(2, 1);  // [B, T, 22, C]
    h = dec0_->forward(h, keep ? &keep->s0 : nullptr);
    return scatter_features(torch::einsum("btjc,jci->btji", {h, out_w_}) + out_b_);  // from [B, T, 22, 13]
  }

  void check(const torch::Tensor& f) const {
    hml::Layout L{joints_};
    if (f.dim() != 3 || f.size(2) != L.dim())
      throw Error("skeleton_vae: expected features [B, T, " + std::to_string(L.dim()) + "]");
    if (f.size(1) % 4)
      throw Error("skeleton_vae: the frame count must be a multiple of 4, got " + std::to_string(f.size(1)));
  }

  // Which feature goes to which (joint, slot); -1 slots stay zero. The root gets its 4 root values
  // and its velocity; joints 1..21 their position, 6D rotation and velocity; feet their contact.
  void build_feature_index(const SkeletonDef& sk) {
    hml::Layout L{joints_};
    std::vector<int64_t> idx(static_cast<size_t>(joints_ * kJointIn), L.dim());  // L.dim() = the zero column
    auto set = [&](int j, int slot, int feature) { idx[static_cast<size_t>(j * kJointIn + slot)] = feature; };
    for (int k = 0; k < 4; ++k) set(0, k, k);
    for (int k = 0; k < 3; ++k) set(0, 4 + k, L.vel() + k);
    for (int j = 1; j < joints_; ++j) {
      for (int k = 0; k < 3; ++k) set(j, k, L.ric() + 3 * (j - 1) + k);
      for (int k = 0; k < 6; ++k) set(j, 3 + k, L.rot() + 6 * (j - 1) + k);
      for (int k = 0; k < 3; ++k) set(j, 9 + k, L.vel() + 3 * j + k);
    }
    const std::vector<int> feet = sk.feet();
    for (size_t k = 0; k < feet.size() && k < 4; ++k) set(feet[k], 12, L.feet() + static_cast<int>(k));
    gather_ = register_buffer("gather_index", torch::tensor(idx, torch::kLong));
  }

  torch::Tensor gather_joints(const torch::Tensor& f) const {
    auto padded = torch::cat({f, torch::zeros({f.size(0), f.size(1), 1}, f.options())}, -1);
    return padded.index_select(2, gather_).view({f.size(0), f.size(1), joints_, kJointIn});
  }

  torch::Tensor scatter_features(const torch::Tensor& y) const {
    hml::Layout L{joints_};
    auto flat = y.reshape({y.size(0), y.size(1), joints_ * kJointIn});
    auto out = torch::zeros({y.size(0), y.size(1), L.dim() + 1}, y.options());
    out = out.index_add(2, gather_, flat);
    return out.narrow(2, 0, L.dim());
  }

  static torch::Tensor pool_time(const torch::Tensor& h) {
    const int64_t b = h.size(0), t = h.size(1), j = h.size(2), c = h.size(3);
    return h.view({b, t / 2, 2, j, c}).mean(2);
  }

  int64_t c_, latent_;
  double kl_, aux_, displacement_;
  TemporalPadding padding_;
  int joints_ = 22;
  int64_t n1_ = 12, groups_ = 7;
  torch::Tensor p1_, p2_, u1_, u2_, gather_, in_w_, in_b_, out_w_, out_b_;
  SkeletoTemporalBlock enc0_{nullptr}, enc1_{nullptr}, enc2_{nullptr}, dec2_{nullptr}, dec1_{nullptr}, dec0_{nullptr};
  torch::nn::Linear to_latent_{nullptr}, from_latent_{nullptr};
};

}  // namespace

EFFORT_REGISTER(MotionVae, "skeleton_vae", SkeletonVae,
                "SALAD-style skeleton-aware VAE: 22->12->7 joints, T->T/4, latent 32 per group");
EFFORT_EXPERIMENT_SECTION(plugin_field("vae", "vae", "skeleton_vae",
                                       "the motion autoencoder (a `vae` plugin), stage 1"));

}  // namespace effort
