// The project's text-motion evaluator (kind "evaluator", name "contrastive_gru"): the encoders of
// the T2M evaluator (Guo et al. 2022) trained with TMR's loss (Petrovich et al. 2023).
// - Motion: two strided temporal convolutions (T -> T/4, the movement encoder) and a
//   bidirectional GRU over the valid frames; its final states -> an MLP -> a unit vector.
// - Text: word embeddings learned here (no GloVe in Debian) and a bidirectional GRU, likewise.
// - Loss: symmetric InfoNCE over the batch with temperature tau. T2M's margin loss takes a
//   shifted batch row as the negative; Bandai's captions are written from labels, so another
//   row often has the very same caption. InfoNCE lets such pairs be masked out of the
//   denominator (they are neither positives nor negatives) and uses every other row at once.
#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/model/text_motion_evaluator.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/npy.h"

namespace effort {
namespace {

namespace rnn = torch::nn::utils::rnn;

/// The final forward and backward states of a bidirectional GRU over the first `lengths` steps.
torch::Tensor final_states(torch::nn::GRU& gru, const torch::Tensor& x, const std::vector<int64_t>& lengths) {
  auto len = torch::tensor(lengths, torch::kLong);
  auto packed = rnn::pack_padded_sequence(x, len, /*batch_first=*/true, /*enforce_sorted=*/false);
  auto out = gru->forward_with_packed_input(packed);
  auto h = std::get<1>(out);  // [2, B, H]
  return torch::cat({h[0], h[1]}, 1);
}

class ContrastiveGru : public TextMotionEvaluator {
 public:
  static Schema schema() {
    return Schema()
        .integer("hidden", 256, 8, 4096, "width of the convolutions and GRUs")
        .integer("word_dim", 128, 4, 4096, "word embedding width")
        .integer("embed", 64, 2, 4096,
                 "embedding dimension (FID's covariance is embed x embed: keep it below the test set's size)")
        .number("temperature", 0.1, 1e-3, 10, "InfoNCE temperature (TMR's 0.1)")
        .number("dropout", 0.1, 0, 0.9, "dropout after each convolution")
        .integer("vocab_size", 2048, 8, 1000000, "maximum vocabulary (words of the training captions)")
        .integer("max_tokens", 32, 2, 512, "captions are cut to this many words");
  }

  explicit ContrastiveGru(const ConfigNode& n)
      : hidden_(n.get_int("hidden")),
        embed_(n.get_int("embed")),
        vocab_size_(n.get_int("vocab_size")),
        max_tokens_(n.get_int("max_tokens")),
        temperature_(n.get_double("temperature")),
        dropout_(n.get_double("dropout")) {
    const int64_t h = hidden_;
    conv1_ = register_module("conv1",
                             torch::nn::Conv1d(torch::nn::Conv1dOptions(hml::kFeatureDim, h, 4).stride(2).padding(1)));
    conv2_ = register_module("conv2", torch::nn::Conv1d(torch::nn::Conv1dOptions(h, h, 4).stride(2).padding(1)));
    motion_in_ = register_module("motion_in", torch::nn::Linear(h, h));
    motion_gru_ = register_module("motion_gru",
                                  torch::nn::GRU(torch::nn::GRUOptions(h, h).batch_first(true).bidirectional(true)));
    motion_out_ = register_module("motion_out", head(h));
    words_embed_ = register_module(
        "words", torch::nn::Embedding(torch::nn::EmbeddingOptions(vocab_size_, n.get_int("word_dim")).padding_idx(0)));
    text_gru_ = register_module(
        "text_gru",
        torch::nn::GRU(torch::nn::GRUOptions(n.get_int("word_dim"), h).batch_first(true).bidirectional(true)));
    text_out_ = register_module("text_out", head(h));
    words_ = {"<pad>", "<unk>"};
    for (size_t i = 0; i < words_.size(); ++i) ids_[words_[i]] = static_cast<int64_t>(i);
  }

  torch::Tensor embed_motion(const torch::Tensor& features, const std::vector<int>& lengths) override {
    const int64_t b = features.size(0);
    if (static_cast<int64_t>(lengths.size()) != b)
      throw Error(ErrorCode::kInvalidArgument, "evaluator", "one length per motion is needed");
    std::vector<int64_t> full, half, quarter;
    for (int l : lengths) {
      if (l < 4 || l % 4 || l > features.size(1))
        throw Error(ErrorCode::kInvalidArgument, "evaluator",
                    "motion length " + std::to_string(l) + " is not a multiple of 4 within the batch's " +
                        std::to_string(features.size(1)) + " frames");
      full.push_back(l);
      half.push_back(l / 2);
      quarter.push_back(l / 4);
    }
    // Positions past a motion's length are zeroed before and after each layer, so that a padded
    // row sees what it sees alone (the convolution's own zero padding).
    auto x = masked(features.transpose(1, 2), full);  // [B, 263, T]
    x = masked(torch::leaky_relu(conv1_(x), 0.2), half);
    x = torch::dropout(x, dropout_, is_training());
    x = masked(torch::leaky_relu(conv2_(x), 0.2), quarter);
    x = torch::dropout(x, dropout_, is_training());
    auto h = final_states(motion_gru_, motion_in_(x.transpose(1, 2)), quarter);
    return torch::nn::functional::normalize(motion_out_->forward(h),
                                            torch::nn::functional::NormalizeFuncOptions().dim(1));
  }

  torch::Tensor embed_text(const std::vector<std::string>& captions) override {
    const int64_t b = static_cast<int64_t>(captions.size());
    std::vector<std::vector<int64_t>> tok(b);
    int64_t len = 1;
    for (int64_t i = 0; i < b; ++i) {
      for (const auto& w : words_of(captions[static_cast<size_t>(i)])) {
        if (static_cast<int64_t>(tok[i].size()) >= max_tokens_) break;
        auto it = ids_.find(w);
        tok[i].push_back(it == ids_.end() ? 1 : it->second);
      }
      if (tok[i].empty()) tok[i].push_back(1);  // an empty caption is one unknown word
      len = std::max<int64_t>(len, static_cast<int64_t>(tok[i].size()));
    }
    auto ids = torch::zeros({b, len}, torch::kLong);
    std::vector<int64_t> lengths;
    for (int64_t i = 0; i < b; ++i) {
      for (size_t k = 0; k < tok[i].size(); ++k) ids[i][static_cast<int64_t>(k)] = tok[i][k];
      lengths.push_back(static_cast<int64_t>(tok[i].size()));
    }
    auto h = final_states(text_gru_, words_embed_(ids), lengths);
    return torch::nn::functional::normalize(text_out_->forward(h),
                                            torch::nn::functional::NormalizeFuncOptions().dim(1));
  }

  torch::Tensor loss(const torch::Tensor& motions, const torch::Tensor& texts,
                     const torch::Tensor& not_negative) override {
    const int64_t b = motions.size(0);
    auto logits = torch::matmul(texts, motions.t()) / temperature_;  // [B texts, B motions]
    auto eye = torch::eye(b, torch::kBool);
    auto excluded = not_negative.logical_and(eye.logical_not());
    logits = logits.masked_fill(excluded, -1e9);
    auto target = torch::arange(b, torch::kLong);
    return 0.5 * (torch::nn::functional::cross_entropy(logits, target) +
                  torch::nn::functional::cross_entropy(logits.t(), target));
  }

  int frame_multiple() const override { return 4; }

  void fit(const std::vector<std::string>& captions) override {
    std::map<std::string, long> counts;
    for (const auto& c : captions)
      for (const auto& w : words_of(c)) counts[w]++;
    std::vector<std::pair<long, std::string>> order;
    for (const auto& kv : counts) order.push_back({-kv.second, kv.first});
    std::sort(order.begin(), order.end());
    for (const auto& [neg, w] : order) {
      if (static_cast<int64_t>(words_.size()) >= vocab_size_) break;
      ids_[w] = static_cast<int64_t>(words_.size());
      words_.push_back(w);
    }
  }

  void save_extra(const std::string& dir) const override {
    std::string text;
    for (const auto& w : words_) text += w + "\n";
    write_file_atomic(dir + "/evaluator_vocab.txt", text);
  }

  void load_extra(const std::string& dir) override {
    const std::string path = dir + "/evaluator_vocab.txt";
    std::ifstream in(path);
    if (!in) throw Error(ErrorCode::kNotFound, path, "the evaluator's vocabulary is missing");
    words_.clear();
    ids_.clear();
    for (std::string w; std::getline(in, w);) {
      ids_[w] = static_cast<int64_t>(words_.size());
      words_.push_back(w);
    }
    if (words_.size() < 2 || words_[0] != "<pad>" || words_[1] != "<unk>")
      throw Error(ErrorCode::kInvalidArgument, path, "not an evaluator vocabulary");
    if (static_cast<int64_t>(words_.size()) > vocab_size_)
      throw Error(ErrorCode::kInvalidArgument, path, "more words than evaluator.vocab_size");
  }

 private:
  torch::nn::Sequential head(int64_t h) {
    return torch::nn::Sequential(torch::nn::Linear(2 * h, h),
                                 torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(0.2)),
                                 torch::nn::Linear(h, embed_));
  }

  static torch::Tensor masked(const torch::Tensor& x, const std::vector<int64_t>& lengths) {
    auto pos = torch::arange(x.size(2)).unsqueeze(0);
    auto valid = pos < torch::tensor(lengths, torch::kLong).unsqueeze(1);  // [B, T']
    return x * valid.unsqueeze(1).to(x.dtype());
  }

  // Lower-cased runs of letters, digits and apostrophes: its own tokenisation, not the generator's.
  static std::vector<std::string> words_of(const std::string& text) {
    std::vector<std::string> out;
    std::string cur;
    for (char ch : text) {
      const unsigned char c = static_cast<unsigned char>(ch);
      if (std::isalnum(c) || ch == '\'')
        cur += static_cast<char>(std::tolower(c));
      else if (!cur.empty())
        out.push_back(cur), cur.clear();
    }
    if (!cur.empty()) out.push_back(cur);
    return out;
  }

  int64_t hidden_, embed_, vocab_size_, max_tokens_;
  double temperature_, dropout_;
  torch::nn::Conv1d conv1_{nullptr}, conv2_{nullptr};
  torch::nn::Linear motion_in_{nullptr};
  torch::nn::GRU motion_gru_{nullptr}, text_gru_{nullptr};
  torch::nn::Sequential motion_out_{nullptr}, text_out_{nullptr};
  torch::nn::Embedding words_embed_{nullptr};
  std::vector<std::string> words_;
  std::map<std::string, int64_t> ids_;
};

}  // namespace

EFFORT_REGISTER(
    TextMotionEvaluator, "contrastive_gru", ContrastiveGru,
    "T2M-style conv + GRU motion and text encoders trained with InfoNCE (the evaluator of `effort eval standard`)");
EFFORT_EXPERIMENT_SECTION(plugin_field("evaluator", "evaluator", "contrastive_gru",
                                       "the text-motion evaluator (`effort train-evaluator`)"));

}  // namespace effort
