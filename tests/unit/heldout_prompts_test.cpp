// The prompt files of experiments/eval are held out: no caption that `effort data prepare` writes
// for any clip of the real archives is one of their prompts, contains one, or is contained in one
// (compared lower-cased, without the final full stop), so a model cannot have seen them verbatim.
// Every file but unknown_words.yaml is written in the captions' words; that one's prompts each
// hold a word no caption uses.
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <set>

#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/data/clip_source.h"
#include "framework/data/prepare.h"
#include "framework/eval/consistency.h"
#include "tests/test_support.h"

namespace effort {
namespace {

std::string normalised(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  while (!s.empty() && (s.back() == '.' || s.back() == ' ')) s.pop_back();
  return s;
}

std::vector<std::string> words_of(const std::string& s) {
  std::vector<std::string> out;
  for (const auto& w : split(s, ' '))
    if (!w.empty()) out.push_back(w);
  return out;
}

/// Whether `needle` occurs in `hay` as whole words.
bool contains_words(const std::string& hay, const std::string& needle) {
  return (" " + hay + " ").find(" " + needle + " ") != std::string::npos;
}

TEST(HeldOutPrompts, NoPreparedCaptionIsContainedInOrContainsThem) {
  // Captions come from the labels in the clip's file name (prepare.cpp), so the names of every
  // clip of both archives give every caption of the prepared data.
  std::set<std::string> captions, vocabulary;
  int clips = 0;
  for_each_clip(test::shared() + "/data/bandai-namco", [&](ClipFile&& f) {
    ++clips;
    const ClipLabels l = labels_from_name(f.name);
    for (const auto& c : captions_for_labels(l.content, l.style)) captions.insert(normalised(c.text));
  });
  EXPECT_EQ(clips, 3076);
  ASSERT_GT(captions.size(), 300u);
  for (const auto& c : captions)
    for (const auto& w : words_of(c)) vocabulary.insert(w);
  int files = 0, prompts = 0, unknown_files = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(EFFORT_SOURCE_DIR) + "/experiments/eval")) {
    if (e.path().extension() != ".yaml") continue;
    ++files;
    const bool unknown = e.path().filename() == "unknown_words.yaml";
    unknown_files += unknown;
    for (const auto& p : load_eval_prompts(e.path().string())) {
      ++prompts;
      const std::string q = normalised(p.text), where = e.path().filename().string() + ": '" + p.text + "'";
      for (const auto& c : captions) {
        EXPECT_FALSE(contains_words(c, q)) << where << " is part of the caption '" << c << "'";
        EXPECT_FALSE(contains_words(q, c)) << where << " contains the caption '" << c << "'";
      }
      int missing = 0;
      for (const auto& w : words_of(q)) missing += !vocabulary.count(w);
      if (unknown)
        EXPECT_GT(missing, 0) << where << " has no word the captions do not use";
      else
        EXPECT_EQ(missing, 0) << where << " uses a word no caption uses (unknown_words.yaml is for those)";
    }
  }
  EXPECT_GE(files, 5);
  EXPECT_EQ(unknown_files, 1);
  EXPECT_GT(prompts, 30);
  // The check itself: a training caption, a part of one and a prompt around one would be caught.
  ASSERT_TRUE(captions.count("a person walks forward"));
  EXPECT_TRUE(contains_words("a person walks forward happily", "a person walks forward"));
  EXPECT_TRUE(contains_words("then a person walks forward", "a person walks forward"));
  EXPECT_FALSE(contains_words("the person walks forward", "a person walks forward"));
}

}  // namespace
}  // namespace effort
