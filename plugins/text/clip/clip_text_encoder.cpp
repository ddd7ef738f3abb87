// The CLIP ViT-B/32 text tower (kind "text", name "clip"), frozen: token + position embeddings,
// causal pre-LN transformer with QuickGELU MLPs, final LayerNorm; all token states are returned
// with a padding mask after the end token. Weights come from a file the user converts once:
//   python3 -c "import torch; m = torch.jit.load('ViT-B-32.pt', map_location='cpu');
//     sd = {k: v for k, v in m.state_dict().items() if not k.startswith('visual.')};
//     torch.save(sd, 'clip_text.pt')"
// (OpenAI key names: token_embedding.weight, positional_embedding, transformer.resblocks.N.{ln_1,
// attn.in_proj_weight, attn.in_proj_bias, attn.out_proj, ln_2, mlp.c_fc, mlp.c_proj}, ln_final.)
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"
#include "framework/model/conditions.h"
#include "plugins/text/clip/clip_tokenizer.h"

namespace effort {
namespace {

class ClipTextEncoder : public TextEncoder {
 public:
  static Schema schema() {
    return Schema()
        .string("weights", "", "state dict of the text tower saved by torch.save (see plugins/text/clip)")
        .string("vocab", shared_data_dir() + "/data/clip/bpe_simple_vocab_16e6.txt.gz", "CLIP's BPE merges file")
        .integer("width", 512, 8, 8192, "transformer width (512 for ViT-B/32)")
        .integer("layers", 12, 1, 128, "transformer layers")
        .integer("heads", 8, 1, 128, "attention heads")
        .integer("context", 77, 2, 1024, "context length")
        .integer("vocab_size", 49408, 49408, 49408, "token embedding rows");
  }

  explicit ClipTextEncoder(const ConfigNode& n)
      : width_(n.get_int("width")),
        layers_(n.get_int("layers")),
        heads_(n.get_int("heads")),
        context_(n.get_int("context")),
        tokenizer_(n.get_string("vocab")) {
    if (width_ % heads_) throw Error(ErrorCode::kConfig, n.where("heads"), "width must be a multiple of heads");
    const int64_t w = width_;
    add("token_embedding.weight", {n.get_int("vocab_size"), w});
    add("positional_embedding", {context_, w});
    for (int64_t l = 0; l < layers_; ++l) {
      std::string p = "transformer.resblocks." + std::to_string(l) + ".";
      add(p + "ln_1.weight", {w});
      add(p + "ln_1.bias", {w});
      add(p + "attn.in_proj_weight", {3 * w, w});
      add(p + "attn.in_proj_bias", {3 * w});
      add(p + "attn.out_proj.weight", {w, w});
      add(p + "attn.out_proj.bias", {w});
      add(p + "ln_2.weight", {w});
      add(p + "ln_2.bias", {w});
      add(p + "mlp.c_fc.weight", {4 * w, w});
      add(p + "mlp.c_fc.bias", {4 * w});
      add(p + "mlp.c_proj.weight", {w, 4 * w});
      add(p + "mlp.c_proj.bias", {w});
    }
    add("ln_final.weight", {w});
    add("ln_final.bias", {w});
    std::string weights = n.get_string("weights");
    if (weights.empty())
      throw Error(ErrorCode::kConfig, n.where("weights"),
                  "the clip text encoder needs weights: convert OpenAI's ViT-B-32.pt as described in "
                  "plugins/text/clip/clip_text_encoder.cpp and set text.weights");
    load(weights);
  }

  TextStates encode(const std::vector<std::string>& captions) override {
    const int64_t b = static_cast<int64_t>(captions.size());
    auto ids = torch::zeros({b, context_}, torch::kLong);
    auto pad = torch::zeros({b, context_}, torch::kBool);
    for (int64_t i = 0; i < b; ++i) {
      auto t = tokenizer_.tokenize(captions[i], static_cast<int>(context_));
      bool after_end = false;
      for (int64_t k = 0; k < context_; ++k) {
        ids[i][k] = t[k];
        pad[i][k] = after_end;
        if (t[k] == tokenizer_.end_token()) after_end = true;
      }
    }
    return {forward_ids(ids), pad};
  }

  /// The final token states for token ids [B, context].
  torch::Tensor forward_ids(const torch::Tensor& ids) {
    torch::NoGradGuard ng;
    const int64_t b = ids.size(0), l = ids.size(1), w = width_, h = heads_, dh = w / h;
    auto x = p("token_embedding.weight").index_select(0, ids.reshape({-1})).view({b, l, w}) +
             p("positional_embedding").narrow(0, 0, l);
    auto causal = torch::full({l, l}, -std::numeric_limits<float>::infinity()).triu(1);
    for (int64_t layer = 0; layer < layers_; ++layer) {
      std::string q = "transformer.resblocks." + std::to_string(layer) + ".";
      auto y = torch::layer_norm(x, {w}, p(q + "ln_1.weight"), p(q + "ln_1.bias"), 1e-5);
      auto qkv = torch::linear(y, p(q + "attn.in_proj_weight"), p(q + "attn.in_proj_bias")).view({b, l, 3, h, dh});
      auto qh = qkv.select(2, 0).transpose(1, 2), kh = qkv.select(2, 1).transpose(1, 2),
           vh = qkv.select(2, 2).transpose(1, 2);
      auto att =
          torch::softmax(torch::matmul(qh, kh.transpose(-2, -1)) / std::sqrt(static_cast<double>(dh)) + causal, -1);
      auto o = torch::matmul(att, vh).transpose(1, 2).reshape({b, l, w});
      x = x + torch::linear(o, p(q + "attn.out_proj.weight"), p(q + "attn.out_proj.bias"));
      y = torch::layer_norm(x, {w}, p(q + "ln_2.weight"), p(q + "ln_2.bias"), 1e-5);
      y = torch::linear(y, p(q + "mlp.c_fc.weight"), p(q + "mlp.c_fc.bias"));
      y = y * torch::sigmoid(1.702 * y);  // QuickGELU
      x = x + torch::linear(y, p(q + "mlp.c_proj.weight"), p(q + "mlp.c_proj.bias"));
    }
    return torch::layer_norm(x, {w}, p("ln_final.weight"), p("ln_final.bias"), 1e-5);
  }

  int64_t dim() const override { return width_; }
  bool trainable() const override { return false; }

 private:
  void add(const std::string& key, std::vector<int64_t> shape) {
    std::string name = key;
    for (auto& c : name)
      if (c == '.') c = '_';
    params_[key] = register_parameter(name, torch::zeros(shape), /*requires_grad=*/false);
  }
  const torch::Tensor& p(const std::string& key) const { return params_.at(key); }

  void load(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorCode::kNotFound, path, "cannot open CLIP weights");
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    c10::IValue v;
    try {
      v = torch::pickle_load(bytes);
    } catch (const c10::Error& e) {
      throw Error(ErrorCode::kInvalidArgument, path,
                  std::string("not a torch.save state dict: ") + e.what_without_backtrace());
    }
    if (!v.isGenericDict()) throw Error(ErrorCode::kInvalidArgument, path, "expected a dict of tensors (a state dict)");
    std::set<std::string> seen;
    torch::NoGradGuard ng;
    for (const auto& kv : v.toGenericDict()) {
      std::string key = kv.key().toStringRef();
      auto it = params_.find(key);
      if (it == params_.end()) {
        if (key == "text_projection" || key == "logit_scale" || starts_with(key, "visual.") ||
            key == "input_resolution" || key == "context_length" || key == "vocab_size")
          continue;  // parts of the full CLIP model the text states do not use
        throw Error(ErrorCode::kInvalidArgument, path, "unexpected key '" + key + "' in CLIP weights");
      }
      auto t = kv.value().toTensor();
      if (t.sizes() != it->second.sizes())
        throw Error(ErrorCode::kInvalidArgument, path,
                    "'" + key + "' has shape " + c10::str(t.sizes()) + ", expected " + c10::str(it->second.sizes()) +
                        " (check text.width / layers / heads / context)");
      it->second.copy_(t.to(torch::kFloat32));
      seen.insert(key);
    }
    for (const auto& kv : params_)
      if (!seen.count(kv.first)) throw Error(ErrorCode::kInvalidArgument, path, "CLIP weights lack '" + kv.first + "'");
  }

  int64_t width_, layers_, heads_, context_;
  ClipTokenizer tokenizer_;
  std::map<std::string, torch::Tensor> params_;
};

}  // namespace

EFFORT_REGISTER(TextEncoder, "clip", ClipTextEncoder,
                "frozen CLIP ViT-B/32 text tower (user-provided weights) with CLIP's BPE tokeniser");

}  // namespace effort
