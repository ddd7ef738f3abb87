// CLIP: the tokeniser against CLIP's own ids, and the text tower against a reference computed by
// Debian's python3-torch on the same (small, random) weights.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/model/conditions.h"
#include "framework/motion/npy.h"
#include "plugins/text/clip/clip_tokenizer.h"

namespace effort {
namespace {

std::string vocab() { return std::string(EFFORT_SHARED_DIR) + "/data/clip/bpe_simple_vocab_16e6.txt.gz"; }

TEST(ClipTokenizer, MatchesClipsOwnIds) {
  ClipTokenizer tok(vocab());
  EXPECT_EQ(tok.vocab_size(), 49408u);
  // Single bytes: "a" is the 65th printable byte (index 64), so "a</w>" is 256 + 64.
  EXPECT_EQ(tok.encode("a"), (std::vector<int64_t>{320}));
  EXPECT_EQ(tok.encode("!"), (std::vector<int64_t>{256}));
  // CLIP's canonical example.
  auto ids = tok.tokenize("a photo of a cat");
  EXPECT_EQ(std::vector<int64_t>(ids.begin(), ids.begin() + 8),
            (std::vector<int64_t>{49406, 320, 1125, 539, 320, 2368, 49407, 0}));
  EXPECT_EQ(ids.size(), 77u);
  // Lower-casing and whitespace collapsing.
  EXPECT_EQ(tok.encode("  A   Photo\tof a CAT "), tok.encode("a photo of a cat"));
  // Over-long text is cut to 77 tokens ending with the end token.
  std::string longtext;
  for (int i = 0; i < 100; ++i) longtext += "walk ";
  auto cut = tok.tokenize(longtext);
  EXPECT_EQ(cut.size(), 77u);
  EXPECT_EQ(cut.back(), 49407);
  EXPECT_THROW(ClipTokenizer("/nonexistent.txt.gz"), Error);
}

TEST(ClipTextEncoder, MatchesPyTorchReferenceOnTheSameWeights) {
  std::filesystem::path test_dir_ =
      std::filesystem::temp_directory_path() / ("effort_clip_" + std::to_string(::getpid()));
  std::filesystem::create_directories(test_dir_);
  const std::string d = test_dir_.string();
  ClipTokenizer tok(vocab());
  std::vector<std::string> prompts = {"a person waves both hands", "someone kicks forward energetically!"};
  NdArray ids;
  ids.shape = {2, 77};
  for (const auto& p : prompts)
    for (int64_t id : tok.tokenize(p)) ids.data.push_back(static_cast<double>(id));
  write_npy(d + "/ids.npy", ids, NpyDtype::kFloat64);
  std::string cmd =
      "/usr/bin/python3 " + std::string(EFFORT_SOURCE_DIR) + "/tests/torch/clip_reference.py " + d + " 32 2 4";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  NdArray ref = read_npy(d + "/reference.npy");
  ASSERT_EQ(ref.shape, (std::vector<size_t>{2, 77, 32}));

  Config c = Config::parse("text: {type: clip, weights: '" + d + "/weights.pt', vocab: '" + vocab() +
                           "', width: 32, layers: 2, heads: 4}\n");
  validate_experiment(c);
  auto enc = Registry<TextEncoder>::instance().create(ConfigNode(c, "text"));
  EXPECT_FALSE(enc->trainable());
  EXPECT_EQ(enc->dim(), 32);
  TextStates s = enc->encode(prompts);
  ASSERT_EQ(s.states.sizes(), (std::vector<int64_t>{2, 77, 32}));
  auto r = torch::from_blob(ref.data.data(), {2, 77, 32}, torch::kFloat64).to(torch::kFloat32);
  EXPECT_LT((s.states - r).abs().max().item<double>(), 1e-4);
  // Padding starts after the end token: "a person waves both hands" is 5 tokens + start + end.
  EXPECT_FALSE(s.pad[0][6].item<bool>());
  EXPECT_TRUE(s.pad[0][7].item<bool>());

  // Wrong sizes name the key and the expected shape.
  Config wrong = Config::parse("text: {type: clip, weights: '" + d + "/weights.pt', vocab: '" + vocab() +
                               "', width: 64, layers: 2, heads: 4}\n");
  validate_experiment(wrong);
  try {
    Registry<TextEncoder>::instance().create(ConfigNode(wrong, "text"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has shape"), std::string::npos) << e.what();
  }
  Config none = Config::parse("text: {type: clip, vocab: '" + vocab() + "'}\n");
  validate_experiment(none);
  EXPECT_THROW(Registry<TextEncoder>::instance().create(ConfigNode(none, "text")), Error);
  std::filesystem::remove_all(test_dir_);
}

}  // namespace
}  // namespace effort
