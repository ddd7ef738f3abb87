// The conformance kit: every in-tree plugin of the kinds it checks keeps its contract, and a plugin broken in one way
// each (leaking padding, mixing rows, ignoring the seed, not saving its state, an undocumented field, a parameter no
// gradient reaches, an autoencoder whose decoder VJP is wrong, one whose loss ignores the batch it is a share of, a
// text encoder that does not save its vocabulary, an evaluator that reads past a motion's length, a dataset with a Std
// of zeros) fails exactly the checks for it, with a message saying what was broken.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/data/dataset.h"
#include "framework/model/conditions.h"
#include "framework/model/text_motion_evaluator.h"
#include "framework/plugin_testing/gtest_kit.h"
#include "framework/plugin_testing/plugin_kit.h"
#include "tests/test_support.h"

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

/// An autoencoder of one linear map each way over blocks of 4 frames.
class TinyVae : public MotionVae {
 public:
  explicit TinyVae(const ConfigNode&) {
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
  int64_t latent_channels() const override { return 8; }
  int64_t latent_groups() const override { return 7; }
  int64_t downsample() const override { return 4; }
  torch::Tensor loss(const torch::Tensor& f, const torch::Tensor& mask, std::map<std::string, double>*,
                     BatchTotals totals) override {
    const double frames = totals.frames > 0 ? static_cast<double>(totals.frames) : mask.sum().item<double>();
    return ((decode(encode(f).mean) - f).square().mean(-1) * mask).sum() / frames;
  }

 protected:
  torch::nn::Linear enc_{nullptr}, dec_{nullptr};
};

/// Its hand-written decoder VJP is twice the true one.
class WrongJacobianVae : public TinyVae {
 public:
  static Schema schema() { return Schema(); }
  using TinyVae::TinyVae;
  DecoderLinearisation linearise_decoder(const torch::Tensor& z) override {
    torch::NoGradGuard no_grad;
    const torch::Tensor w = dec_->weight.detach();
    return {decode(z), [w, z](const torch::Tensor& cot) {
              const int64_t r = cot.size(0), b = z.size(0), t = z.size(1);
              return 2 * torch::matmul(cot.reshape({r, b, t, 4 * 263}), w).view({r, b, t, 7, 8});
            }};
  }
};

/// Averages its loss over its own rows, not the whole batch's: each rank's share is too large.
class OwnBatchVae : public TinyVae {
 public:
  static Schema schema() { return Schema(); }
  using TinyVae::TinyVae;
  torch::Tensor loss(const torch::Tensor& f, const torch::Tensor& mask, std::map<std::string, double>*,
                     BatchTotals) override {
    return ((decode(encode(f).mean) - f).square().mean(-1) * mask).sum() / mask.sum();
  }
};

/// A text encoder of one embedding over the words it was fitted on, which saves no vocabulary.
class ForgetsVocabulary : public TextEncoder {
 public:
  static Schema schema() { return Schema(); }
  explicit ForgetsVocabulary(const ConfigNode&) { embed_ = register_module("embed", torch::nn::Embedding(64, 16)); }
  void fit(const std::vector<std::string>& captions) override {
    for (const std::string& c : captions)
      for (const std::string& w : words(c))
        if (!ids_.count(w) && ids_.size() < 63) ids_[w] = static_cast<int64_t>(ids_.size()) + 1;
  }
  TextStates encode(const std::vector<std::string>& captions) override {
    int64_t len = 1;
    for (const std::string& c : captions) len = std::max<int64_t>(len, static_cast<int64_t>(words(c).size()));
    auto ids = torch::zeros({static_cast<int64_t>(captions.size()), len}, torch::kLong);
    auto pad = torch::ones({static_cast<int64_t>(captions.size()), len}, torch::kBool);
    for (size_t i = 0; i < captions.size(); ++i) {
      const auto ws = words(captions[i]);
      for (size_t k = 0; k < ws.size(); ++k) {
        ids[static_cast<int64_t>(i)][static_cast<int64_t>(k)] = ids_.count(ws[k]) ? ids_.at(ws[k]) : 0;
        pad[static_cast<int64_t>(i)][static_cast<int64_t>(k)] = false;
      }
    }
    return {embed_(ids), pad};
  }
  int64_t dim() const override { return 16; }
  bool trainable() const override { return true; }
  std::vector<std::string> unknown_words(const std::string& caption) const override {
    std::vector<std::string> out;
    for (const std::string& w : words(caption))
      if (!ids_.count(w)) out.push_back(w);
    return out;
  }
  std::vector<std::string> vocabulary() const override {
    std::vector<std::string> v;
    for (const auto& kv : ids_) v.push_back(kv.first);
    return v;
  }

 private:
  static std::vector<std::string> words(const std::string& c) {
    std::vector<std::string> out;
    std::istringstream in(c);
    for (std::string w; in >> w;) out.push_back(w);
    return out;
  }
  torch::nn::Embedding embed_{nullptr};
  std::map<std::string, int64_t> ids_;
};

/// An evaluator whose motion embedding averages every frame of the batch's length, past the
/// motion's own included.
class ReadsPaddingEvaluator : public TextMotionEvaluator {
 public:
  static Schema schema() { return Schema(); }
  explicit ReadsPaddingEvaluator(const ConfigNode&) {
    motion_ = register_module("motion", torch::nn::Linear(263, 8));
    text_ = register_module("text", torch::nn::Embedding(32, 8));
  }
  torch::Tensor embed_motion(const torch::Tensor& f, const std::vector<int>&) override { return motion_(f.mean(1)); }
  torch::Tensor embed_text(const std::vector<std::string>& captions) override {
    std::vector<int64_t> ids;
    for (const std::string& c : captions) ids.push_back(static_cast<int64_t>(c.size() % 32));
    return text_(torch::tensor(ids, torch::kLong));
  }
  torch::Tensor loss(const torch::Tensor& m, const torch::Tensor& t, const torch::Tensor&) override {
    return torch::nn::functional::cross_entropy(torch::matmul(t, m.t()), torch::arange(m.size(0)));
  }
  int frame_multiple() const override { return 4; }

 private:
  torch::nn::Linear motion_{nullptr};
  torch::nn::Embedding text_{nullptr};
};

/// One motion with a Std of zeros.
class ZeroStdDataset : public Dataset {
 public:
  static Schema schema() { return Schema(); }
  explicit ZeroStdDataset(const ConfigNode&) {
    item_.id = "still";
    item_.features = {{4, 263}, std::vector<double>(4 * 263, 0.0)};
    item_.captions = {Caption{"a person stands still", {}, 0, 0}};
    mean_ = {{263}, std::vector<double>(263, 0.0)};
    std_ = mean_;
  }
  size_t size() const override { return 1; }
  const MotionItem& item(size_t) const override { return item_; }
  const NdArray& mean() const override { return mean_; }
  const NdArray& std() const override { return std_; }
  NdArray joints(size_t) const override { return {{4, 22, 3}, std::vector<double>(4 * 22 * 3, 0.0)}; }
  std::string describe() const override { return "one still motion"; }

 private:
  MotionItem item_;
  NdArray mean_, std_;
};

/// The one real HumanML3D clip of the shared data as a dataset folder with a training split.
std::string hml_sample_folder(const std::string& dir) {
  namespace fs = std::filesystem;
  for (const char* sub : {"new_joint_vecs", "new_joints", "texts"}) fs::create_directories(dir + "/" + sub);
  for (const char* f : {"new_joint_vecs/012314.npy", "new_joints/012314.npy", "Mean.npy", "Std.npy"})
    fs::copy_file(test::hml_sample() + "/" + f, dir + "/" + f);
  test::write_text(dir + "/texts/012314.txt",
                   "a man walks in a circle.#a/DET man/NOUN walk/VERB in/ADP a/DET circle/NOUN#0.0#0.0\n");
  test::write_text(dir + "/train.txt", "012314\n");
  return dir;
}

/// A CLIP text tower of width 16 and one layer, random, as the clip encoder reads it.
std::string tiny_clip_weights(const std::string& path) {
  constexpr int64_t w = 16;
  c10::Dict<std::string, torch::Tensor> d;
  torch::manual_seed(5);
  auto put = [&](const std::string& key, std::vector<int64_t> shape) { d.insert(key, torch::randn(shape) * 0.1); };
  put("token_embedding.weight", {49408, w});
  put("positional_embedding", {77, w});
  const std::string p = "transformer.resblocks.0.";
  for (const char* n :
       {"ln_1.weight", "ln_1.bias", "attn.out_proj.bias", "ln_2.weight", "ln_2.bias", "mlp.c_proj.bias"})
    put(p + n, {w});
  put(p + "attn.in_proj_weight", {3 * w, w});
  put(p + "attn.in_proj_bias", {3 * w});
  put(p + "attn.out_proj.weight", {w, w});
  put(p + "mlp.c_fc.weight", {4 * w, w});
  put(p + "mlp.c_fc.bias", {4 * w});
  put(p + "mlp.c_proj.weight", {w, 4 * w});
  put("ln_final.weight", {w});
  put("ln_final.bias", {w});
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(d));
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

}  // namespace

EFFORT_REGISTER(Dataset, "kit_broken_dataset_zero_std", ZeroStdDataset, "test: a Std of zeros");
EFFORT_REGISTER(TextMotionEvaluator, "kit_broken_evaluator_reads_padding", ReadsPaddingEvaluator,
                "test: a motion embedding over the padding too");
EFFORT_REGISTER(TextEncoder, "kit_broken_text_forgets_vocabulary", ForgetsVocabulary,
                "test: a vocabulary it does not save");
EFFORT_REGISTER(MotionVae, "kit_broken_vae_jacobian", WrongJacobianVae, "test: a decoder VJP twice the true one");
EFFORT_REGISTER(MotionVae, "kit_broken_vae_own_batch", OwnBatchVae, "test: a loss over its own rows, not the batch's");
EFFORT_REGISTER(SubLayer, "kit_broken_leaks_padding", LeaksPadding, "test: mixes padded frames into valid ones");
EFFORT_REGISTER(SubLayer, "kit_broken_mixes_rows", MixesRows, "test: mixes the rows of a batch");
EFFORT_REGISTER(SubLayer, "kit_broken_ignores_seed", IgnoresSeed, "test: initialises from its own generator");
EFFORT_REGISTER(SubLayer, "kit_broken_unsaved_state", UnsavedState, "test: state outside its parameters and buffers");
EFFORT_REGISTER(SubLayer, "kit_broken_undocumented", Undocumented, "test: a field with no doc");
EFFORT_REGISTER(SubLayer, "kit_broken_dead_parameter", DeadParameter, "test: a parameter its output never uses");

namespace {

TEST(PluginKit, EveryInTreePluginOfTheKitsKindsKeepsItsContract) {
  const std::string weights =
      tiny_clip_weights((std::filesystem::temp_directory_path() / ("kit-clip-" + std::to_string(::getpid()))).string());
  test::TempDir data;
  const std::string sample = hml_sample_folder(data.path());
  int checked = 0;
  for (const std::string& kind : kit_kinds())
    for (const PluginInfo* p : registries::find(kind)->list()) {
      if (p->name.rfind(kBroken, 0) == 0) continue;
      if (kind == "dataset") {
        // A reader needs data: without a folder named it says so.
        const auto needs = check_plugin_contract(kind, p->name, {"data.root=" + data.path() + "/nothing-here"});
        ASSERT_EQ(needs.size(), 1u);
        EXPECT_EQ(needs[0].check, "build");
        EFFORT_EXPECT_CONTRACT(kind, p->name, "data.root=" + sample);
      } else if (kind == "text" && p->name == "clip") {
        // Its weights are the user's: without them it says what it needs.
        const auto needs = check_plugin_contract(kind, p->name);
        ASSERT_EQ(needs.size(), 1u);
        EXPECT_EQ(needs[0].check, "needs");
        EXPECT_NE(needs[0].message.find("text.weights"), std::string::npos) << needs[0].message;
        EFFORT_EXPECT_CONTRACT(kind, p->name, "text.weights=" + weights, "text.width=16", "text.layers=1",
                               "text.heads=2");
      } else {
        EFFORT_EXPECT_CONTRACT(kind, p->name);
      }
      ++checked;
    }
  std::filesystem::remove(weights);
  // ema, global_embedding, none, adverb_text, the five sub-layers, skeleton_vae, learned, clip,
  // contrastive_gru, humanml3d
  EXPECT_GE(checked, 14);
}

// Each broken plugin fails the checks for what is wrong with it, each with its message, and no
// other. Mixing rows and keeping state outside the module break data-parallel training too.
TEST(PluginKit, EachSeededDefectFailsItsCheckWithAMessage) {
  using Expected = std::map<std::string, std::string>;  // check -> part of its message
  const std::string kDataParallel = "off one process's";
  const std::vector<std::pair<std::string, Expected>> defects = {
      {"leaks_padding", {{"padding", "changing padded frames moved valid frames' outputs"}}},
      {"mixes_rows", {{"rows", "with the other rows of its batch"}, {"data_parallel", kDataParallel}}},
      {"ignores_seed", {{"seed", "differs between two constructions under one torch seed"}}},
      {"unsaved_state",
       {{"save_load", "saved and loaded into a fresh instance, its output differs"}, {"data_parallel", kDataParallel}}},
      {"undocumented", {{"schema", "field 'strength' has no doc"}}},
      {"dead_parameter", {{"gradients", "parameter 'unused' gets no gradient"}}},
      {"vae_jacobian", {{"linearisation", "its vector-Jacobian product is off autograd's"}}},
      {"vae_own_batch", {{"data_parallel", kDataParallel}}},
      {"text_forgets_vocabulary", {{"save_load", "its states differ (a vocabulary or other state it does not save?)"}}},
      {"evaluator_reads_padding", {{"rows", "a motion's embedding changes by"}}},
      {"dataset_zero_std", {{"statistics", "Std has an entry that is not positive"}}},
  };
  for (const auto& [what, expected] : defects) {
    const std::string name = kBroken + what;
    const std::string kind = what.substr(0, what.find('_'));
    const std::string registry =
        kind == "vae" || kind == "text" || kind == "evaluator" || kind == "dataset" ? kind : "denoiser";
    const std::vector<ContractFailure> failures = check_plugin_contract(registry, name);
    std::map<std::string, int> seen;
    for (const ContractFailure& f : failures) {
      ++seen[f.check];
      auto it = expected.find(f.check);
      ASSERT_NE(it, expected.end()) << name << " failed an unexpected check: " << f.check << ": " << f.message;
      EXPECT_NE(f.message.find(it->second), std::string::npos) << name << ": " << f.message;
    }
    for (const auto& [check, message] : expected) {
      EXPECT_EQ(seen[check], 1) << name << " did not fail " << check << " once";
      EXPECT_NE(describe(registry, name, failures).find(registry + "/" + name + ": " + check + ": "),
                std::string::npos);
    }
  }
}

TEST(PluginKit, AnUnknownPluginOrKindIsAnError) {
  EXPECT_THROW(check_plugin_contract("denoiser", "no_such_layer"), Error);
  EXPECT_THROW(check_plugin_contract("bvh_preset", "bandai"), Error);
  EXPECT_THROW(check_plugin_contract("text", "no_such_encoder"), Error);
}

}  // namespace
}  // namespace effort
