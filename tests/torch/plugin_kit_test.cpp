// The conformance kit: every in-tree conditioning module and denoiser sub-layer keeps its
// contract, and a plugin broken in one way each (leaking padding, mixing rows, ignoring the seed,
// not saving its state, an undocumented field, a parameter no gradient reaches, an autoencoder
// whose decoder VJP is wrong) fails exactly the check for it, with a message saying what was broken.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>
#include <random>

#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/conditions.h"
#include "framework/plugin_testing/gtest_kit.h"
#include "framework/plugin_testing/plugin_kit.h"

namespace effort {
namespace {

constexpr const char* kBroken = "kit_broken_";

/// What the broken layers share: a linear map of the latent token.
class BrokenBase : public SubLayer {
 public:
  explicit BrokenBase(const ConfigNode& n) {
    const int64_t d = n.get_int("dim");
    lin_ = register_module("lin", torch::nn::Linear(d, d));
  }

 protected:
  torch::nn::Linear lin_{nullptr};
};

/// Mixes every frame into every other, padded ones included.
class LeaksPadding : public BrokenBase {
 public:
  static Schema schema() { return Schema(); }
  using BrokenBase::BrokenBase;
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override {
    return lin_(x) + x.mean(1, /*keepdim=*/true);
  }
};

/// Mixes the rows of its batch.
class MixesRows : public BrokenBase {
 public:
  static Schema schema() { return Schema(); }
  using BrokenBase::BrokenBase;
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return lin_(x) + x.mean(0, true); }
};

/// Draws its starting weights from its own generator, not torch's.
class IgnoresSeed : public BrokenBase {
 public:
  static Schema schema() { return Schema(); }
  explicit IgnoresSeed(const ConfigNode& n) : BrokenBase(n) {
    std::random_device rd;
    torch::NoGradGuard g;
    lin_->bias.fill_(static_cast<double>(rd()) / static_cast<double>(std::random_device::max()));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return lin_(x); }
};

/// Keeps a random scale in a member it neither registers nor saves.
class UnsavedState : public BrokenBase {
 public:
  static Schema schema() { return Schema(); }
  explicit UnsavedState(const ConfigNode& n) : BrokenBase(n), scale_(torch::rand({n.get_int("dim")})) {}
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return lin_(x) * scale_; }

 private:
  torch::Tensor scale_;
};

/// Declares a field without saying what it is.
class Undocumented : public BrokenBase {
 public:
  static Schema schema() { return Schema().number("strength", 1, 0, 2, ""); }
  using BrokenBase::BrokenBase;
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return lin_(x); }
};

/// Registers a parameter its output never uses.
class DeadParameter : public BrokenBase {
 public:
  static Schema schema() { return Schema(); }
  explicit DeadParameter(const ConfigNode& n) : BrokenBase(n) {
    unused_ = register_parameter("unused", torch::randn({4}));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return lin_(x); }

 private:
  torch::Tensor unused_;
};

/// An autoencoder of one linear map each way over blocks of 4 frames, whose hand-written
/// decoder VJP is twice the true one.
class WrongJacobianVae : public MotionVae {
 public:
  static Schema schema() { return Schema(); }
  explicit WrongJacobianVae(const ConfigNode&) {
    enc_ = register_module("enc", torch::nn::Linear(4 * 263, 7 * 8));
    dec_ = register_module("dec", torch::nn::Linear(7 * 8, 4 * 263));
  }
  Encoded encode(const torch::Tensor& f) override {
    auto m = enc_(f.reshape({f.size(0), f.size(1) / 4, 4 * 263})).view({f.size(0), f.size(1) / 4, 7, 8});
    return {m, torch::zeros_like(m)};
  }
  torch::Tensor decode(const torch::Tensor& z) override {
    return dec_(z.reshape({z.size(0), z.size(1), 56})).view({z.size(0), z.size(1) * 4, 263});
  }
  DecoderLinearisation linearise_decoder(const torch::Tensor& z) override {
    torch::NoGradGuard no_grad;
    const torch::Tensor w = dec_->weight.detach();
    return {decode(z), [w, z](const torch::Tensor& cot) {
              const int64_t r = cot.size(0), b = z.size(0), t = z.size(1);
              return 2 * torch::matmul(cot.reshape({r, b, t, 4 * 263}), w).view({r, b, t, 7, 8});
            }};
  }
  int64_t latent_channels() const override { return 8; }
  int64_t latent_groups() const override { return 7; }
  int64_t downsample() const override { return 4; }
  torch::Tensor loss(const torch::Tensor& f, const torch::Tensor& mask, std::map<std::string, double>*,
                     BatchTotals) override {
    return ((decode(encode(f).mean) - f).square().mean(-1) * mask).sum() / mask.sum();
  }

 private:
  torch::nn::Linear enc_{nullptr}, dec_{nullptr};
};

}  // namespace

EFFORT_REGISTER(MotionVae, "kit_broken_vae_jacobian", WrongJacobianVae, "test: a decoder VJP twice the true one");
EFFORT_REGISTER(SubLayer, "kit_broken_leaks_padding", LeaksPadding, "test: mixes padded frames into valid ones");
EFFORT_REGISTER(SubLayer, "kit_broken_mixes_rows", MixesRows, "test: mixes the rows of a batch");
EFFORT_REGISTER(SubLayer, "kit_broken_ignores_seed", IgnoresSeed, "test: initialises from its own generator");
EFFORT_REGISTER(SubLayer, "kit_broken_unsaved_state", UnsavedState, "test: state outside its parameters and buffers");
EFFORT_REGISTER(SubLayer, "kit_broken_undocumented", Undocumented, "test: a field with no doc");
EFFORT_REGISTER(SubLayer, "kit_broken_dead_parameter", DeadParameter, "test: a parameter its output never uses");

namespace {

TEST(PluginKit, EveryInTreeConditioningSubLayerAndVaeKeepsItsContract) {
  int checked = 0;
  for (const std::string& kind : kit_kinds())
    for (const PluginInfo* p : registries::find(kind)->list()) {
      if (p->name.rfind(kBroken, 0) == 0) continue;
      EFFORT_EXPECT_CONTRACT(kind, p->name);
      ++checked;
    }
  EXPECT_GE(checked, 10);  // ema, global_embedding, none, adverb_text, the five sub-layers, skeleton_vae
}

// Each broken plugin fails the one check for what is wrong with it, and no other.
TEST(PluginKit, EachSeededDefectFailsItsCheckWithAMessage) {
  const std::vector<std::tuple<std::string, std::string, std::string>> defects = {
      {"leaks_padding", "padding", "changing padded frames moved valid frames' outputs"},
      {"mixes_rows", "rows", "with the other rows of its batch"},
      {"ignores_seed", "seed", "differs between two constructions under one torch seed"},
      {"unsaved_state", "save_load", "saved and loaded into a fresh instance, its output differs"},
      {"undocumented", "schema", "field 'strength' has no doc"},
      {"dead_parameter", "gradients", "parameter 'unused' gets no gradient"},
      {"vae_jacobian", "linearisation", "its vector-Jacobian product is off autograd's"},
  };
  for (const auto& [what, check, message] : defects) {
    const std::string name = kBroken + what;
    const std::string kind = what == "vae_jacobian" ? "vae" : "denoiser";
    const std::vector<ContractFailure> failures = check_plugin_contract(kind, name);
    ASSERT_FALSE(failures.empty()) << name << " passed the kit";
    for (const ContractFailure& f : failures) {
      EXPECT_EQ(f.check, check) << name << ": " << f.message;
      EXPECT_NE(f.message.find(message), std::string::npos) << name << ": " << f.message;
    }
    EXPECT_NE(describe(kind, name, failures).find(kind + "/" + name + ": " + check + ": "), std::string::npos);
  }
}

TEST(PluginKit, AnUnknownPluginOrKindIsAnError) {
  EXPECT_THROW(check_plugin_contract("denoiser", "no_such_layer"), Error);
  EXPECT_THROW(check_plugin_contract("dataset", "humanml3d"), Error);
}

}  // namespace
}  // namespace effort
