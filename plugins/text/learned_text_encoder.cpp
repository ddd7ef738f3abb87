// The default text encoder (kind "text"): a word vocabulary built from the training captions and
// a small transformer trained together with the denoiser.
#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>

#include <libstemmer.h>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/model/attention.h"
#include "framework/model/conditions.h"
#include "framework/motion/npy.h"

namespace effort {
namespace {

/// Pre-LN transformer encoder layer with key padding.
class EncoderLayerImpl : public torch::nn::Module {
 public:
  EncoderLayerImpl(int64_t d, int64_t heads) {
    ln1_ = register_module("ln1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    ln2_ = register_module("ln2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    attn_ = register_module("attn", MultiHeadAttention(d, heads));
    ff_ = register_module(
        "ff", torch::nn::Sequential(torch::nn::Linear(d, 4 * d), torch::nn::GELU(), torch::nn::Linear(4 * d, d)));
  }
  torch::Tensor forward(torch::Tensor x, const torch::Tensor& pad) {
    auto h = ln1_(x);
    x = x + attn_(h, h, pad);
    return x + ff_->forward(ln2_(x));
  }

 private:
  torch::nn::LayerNorm ln1_{nullptr}, ln2_{nullptr};
  MultiHeadAttention attn_{nullptr};
  torch::nn::Sequential ff_{nullptr};
};
TORCH_MODULE(EncoderLayer);

class LearnedTextEncoder : public TextEncoder {
 public:
  static Schema schema() {
    return Schema()
        .integer("dim", 256, 8, 4096, "token state width")
        .integer("layers", 2, 1, 24, "transformer layers")
        .integer("heads", 4, 1, 64, "attention heads")
        .integer("vocab_size", 4096, 16, 1000000, "maximum vocabulary (words seen in training captions)")
        .integer("max_tokens", 32, 2, 512, "captions are cut to this many tokens (start token included)")
        .boolean("stem", false,
                 "reduce each word to its Snowball (English) stem, so that punch, punches and punching share a "
                 "token; the vocabulary then holds stems");
  }

  explicit LearnedTextEncoder(const ConfigNode& n)
      : dim_(n.get_int("dim")), vocab_size_(n.get_int("vocab_size")), max_tokens_(n.get_int("max_tokens")) {
    if (n.get_bool("stem")) {
      stemmer_.reset(sb_stemmer_new("english", "UTF_8"));
      if (!stemmer_) throw Error(ErrorCode::kInternal, n.where("stem"), "libstemmer has no English stemmer");
    }
    embed_ = register_module("embed", torch::nn::Embedding(vocab_size_, dim_));
    for (int64_t i = 0; i < n.get_int("layers"); ++i)
      layers_.push_back(register_module("layer" + std::to_string(i), EncoderLayer(dim_, n.get_int("heads"))));
    norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim_})));
    words_ = {"<pad>", "<start>", "<unk>"};
    for (size_t i = 0; i < words_.size(); ++i) ids_[words_[i]] = static_cast<int64_t>(i);
  }

  // The caption's words as tokens: lower-cased, and stemmed where the encoder stems.
  std::vector<std::string> tokens_of(const std::string& text) const { return tokens_of(words_of(text)); }
  std::vector<std::string> tokens_of(std::vector<std::string> words) const {
    if (stemmer_) {
      std::lock_guard<std::mutex> l(stem_mu_);  // a Snowball stemmer keeps state between calls
      for (auto& w : words) {
        const sb_symbol* st =
            sb_stemmer_stem(stemmer_.get(), reinterpret_cast<const sb_symbol*>(w.data()), static_cast<int>(w.size()));
        if (st) w.assign(reinterpret_cast<const char*>(st), static_cast<size_t>(sb_stemmer_length(stemmer_.get())));
      }
    }
    return words;
  }

  static std::vector<std::string> words_of(const std::string& text) {
    std::vector<std::string> out;
    std::string cur;
    for (char ch : text) {
      unsigned char c = static_cast<unsigned char>(ch);
      if (std::isalnum(c) || ch == '\'')
        cur += static_cast<char>(std::tolower(c));
      else if (!cur.empty()) {
        out.push_back(cur);
        cur.clear();
      }
    }
    if (!cur.empty()) out.push_back(cur);
    return out;
  }

  void fit(const std::vector<std::string>& captions) override {
    std::map<std::string, long> counts;
    // Each stem's inflections as the captions spell them: a user is shown words, not stems.
    std::map<std::string, std::map<std::string, long>> spellings;
    for (const auto& c : captions) {
      const std::vector<std::string> words = words_of(c), tokens = tokens_of(words);
      for (size_t i = 0; i < tokens.size(); ++i) {
        counts[tokens[i]]++;
        spellings[tokens[i]][words[i]]++;
      }
    }
    std::vector<std::pair<long, std::string>> order;
    for (const auto& kv : counts) order.push_back({-kv.second, kv.first});
    std::sort(order.begin(), order.end());
    for (const auto& [neg, w] : order) {
      if (static_cast<int64_t>(words_.size()) >= vocab_size_) break;
      if (ids_.count(w)) continue;
      ids_[w] = static_cast<int64_t>(words_.size());
      words_.push_back(w);
      // The most frequent spelling (the first in order on a tie).
      std::string shown = w;
      long best = 0;
      for (const auto& [spelling, n] : spellings[w])
        if (n > best) best = n, shown = spelling;
      if (shown != w) shown_[w] = shown;
    }
  }

  TextStates encode(const std::vector<std::string>& captions) override {
    const int64_t b = static_cast<int64_t>(captions.size());
    std::vector<std::vector<int64_t>> tok(b);
    int64_t len = 1;
    for (int64_t i = 0; i < b; ++i) {
      tok[i].push_back(1);
      for (const auto& w : tokens_of(captions[i])) {
        if (static_cast<int64_t>(tok[i].size()) >= max_tokens_) break;
        auto it = ids_.find(w);
        tok[i].push_back(it == ids_.end() ? 2 : it->second);
      }
      len = std::max<int64_t>(len, static_cast<int64_t>(tok[i].size()));
    }
    auto ids = torch::zeros({b, len}, torch::kLong);
    auto pad = torch::ones({b, len}, torch::kBool);
    for (int64_t i = 0; i < b; ++i)
      for (size_t k = 0; k < tok[i].size(); ++k) {
        ids[i][static_cast<int64_t>(k)] = tok[i][k];
        pad[i][static_cast<int64_t>(k)] = false;
      }
    auto x = embed_(ids) + sinusoidal_embedding(torch::arange(len), dim_).unsqueeze(0);
    for (auto& l : layers_) x = l(x, pad);
    return {norm_(x), pad};
  }

  int64_t dim() const override { return dim_; }
  bool trainable() const override { return true; }

  std::vector<std::string> unknown_words(const std::string& caption) const override {
    // The words as the user typed them (lower-cased), though the test is on their tokens.
    std::vector<std::string> out;
    const std::vector<std::string> words = words_of(caption), tokens = tokens_of(words);
    for (size_t i = 0; i < words.size(); ++i)
      if (!ids_.count(tokens[i]) && std::find(out.begin(), out.end(), words[i]) == out.end()) out.push_back(words[i]);
    return out;
  }
  std::vector<std::string> vocabulary() const override {
    // The first three are <pad>, <start>, <unk>: tokens, not words a prompt can use. A stem is
    // shown as the captions' most frequent word for it (walk -> walks), which reads back to it.
    std::vector<std::string> out;
    for (size_t i = std::min<size_t>(3, words_.size()); i < words_.size(); ++i) {
      auto it = shown_.find(words_[i]);
      out.push_back(it == shown_.end() ? words_[i] : it->second);
    }
    return out;
  }

  // One token a line; a stem is followed by a tab and the word shown for it.
  void save_extra(const std::string& dir) const override {
    std::string text;
    for (const auto& w : words_) {
      auto it = shown_.find(w);
      text += it == shown_.end() ? w + "\n" : w + "\t" + it->second + "\n";
    }
    write_file_atomic(dir + "/vocab.txt", text);
  }
  void load_extra(const std::string& dir) override {
    std::ifstream in(dir + "/vocab.txt");
    if (!in) throw Error(ErrorCode::kNotFound, dir + "/vocab.txt", "the learned text encoder's vocabulary is missing");
    words_.clear();
    ids_.clear();
    shown_.clear();
    for (std::string line; std::getline(in, line);) {
      const size_t tab = line.find('\t');
      const std::string w = line.substr(0, tab);
      if (tab != std::string::npos) {
        // Shown only where it reads back to its token; else the token itself is shown.
        const std::string shown = line.substr(tab + 1);
        const std::vector<std::string> back = tokens_of(shown);
        if (back.size() == 1 && back[0] == w) shown_[w] = shown;
      }
      ids_[w] = static_cast<int64_t>(words_.size());
      words_.push_back(w);
    }
    if (static_cast<int64_t>(words_.size()) > vocab_size_)
      throw Error(dir + "/vocab.txt: more words than text.vocab_size");
  }

 private:
  int64_t dim_, vocab_size_, max_tokens_;
  torch::nn::Embedding embed_{nullptr};
  std::vector<EncoderLayer> layers_;
  torch::nn::LayerNorm norm_{nullptr};
  std::vector<std::string> words_;
  std::map<std::string, int64_t> ids_;
  std::map<std::string, std::string> shown_;  // a stem's word, where the two differ
  struct StemmerFree {
    void operator()(sb_stemmer* s) const { sb_stemmer_delete(s); }
  };
  std::unique_ptr<sb_stemmer, StemmerFree> stemmer_;
  mutable std::mutex stem_mu_;
};

}  // namespace

EFFORT_REGISTER(TextEncoder, "learned", LearnedTextEncoder,
                "word vocabulary + small transformer, trained with the denoiser (default)");
EFFORT_EXPERIMENT_SECTION(plugin_field("text", "text", "learned", "the text encoder (a `text` plugin)"));

}  // namespace effort
