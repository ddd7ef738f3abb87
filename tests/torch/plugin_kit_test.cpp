// The conformance kit: every in-tree conditioning module and denoiser sub-layer keeps its
// contract, and a plugin broken in one way each (leaking padding, mixing rows, ignoring the seed,
// not saving its state, an undocumented field, a parameter no gradient reaches) fails exactly the
// check for it, with a message saying what was broken.
#include <gtest/gtest.h>
#include <torch/torch.h>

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

}  // namespace

EFFORT_REGISTER(SubLayer, "kit_broken_leaks_padding", LeaksPadding, "test: mixes padded frames into valid ones");
EFFORT_REGISTER(SubLayer, "kit_broken_mixes_rows", MixesRows, "test: mixes the rows of a batch");
EFFORT_REGISTER(SubLayer, "kit_broken_ignores_seed", IgnoresSeed, "test: initialises from its own generator");
EFFORT_REGISTER(SubLayer, "kit_broken_unsaved_state", UnsavedState, "test: state outside its parameters and buffers");
EFFORT_REGISTER(SubLayer, "kit_broken_undocumented", Undocumented, "test: a field with no doc");
EFFORT_REGISTER(SubLayer, "kit_broken_dead_parameter", DeadParameter, "test: a parameter its output never uses");

namespace {

TEST(PluginKit, EveryInTreeConditioningAndSubLayerKeepsItsContract) {
  int checked = 0;
  for (const std::string& kind : kit_kinds())
    for (const PluginInfo* p : registries::find(kind)->list()) {
      if (p->name.rfind(kBroken, 0) == 0) continue;
      EFFORT_EXPECT_CONTRACT(kind, p->name);
      ++checked;
    }
  EXPECT_GE(checked, 9);  // ema, global_embedding, none, adverb_text and the five sub-layers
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
  };
  for (const auto& [what, check, message] : defects) {
    const std::string name = kBroken + what;
    const std::vector<ContractFailure> failures = check_plugin_contract("denoiser", name);
    ASSERT_FALSE(failures.empty()) << name << " passed the kit";
    for (const ContractFailure& f : failures) {
      EXPECT_EQ(f.check, check) << name << ": " << f.message;
      EXPECT_NE(f.message.find(message), std::string::npos) << name << ": " << f.message;
    }
    EXPECT_NE(describe("denoiser", name, failures).find("denoiser/" + name + ": " + check + ": "), std::string::npos);
  }
}

TEST(PluginKit, AnUnknownPluginOrKindIsAnError) {
  EXPECT_THROW(check_plugin_contract("denoiser", "no_such_layer"), Error);
  EXPECT_THROW(check_plugin_contract("dataset", "humanml3d"), Error);
}

}  // namespace
}  // namespace effort
