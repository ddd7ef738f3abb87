// The held-out selectivity prompts are held out: no caption that `effort data prepare` writes for
// any clip of the real archives contains one of them (compared lower-cased, without the final
// full stop), so a model cannot have seen them verbatim.
#include <gtest/gtest.h>

#include <cctype>
#include <set>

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

TEST(HeldOutPrompts, NoPreparedCaptionContainsThem) {
  // Captions come from the labels in the clip's file name (prepare.cpp), so the names of every
  // clip of both archives give every caption of the prepared data.
  std::set<std::string> captions;
  int clips = 0;
  for_each_clip(test::shared() + "/data/bandai-namco", [&](ClipFile&& f) {
    ++clips;
    const ClipLabels l = labels_from_name(f.name);
    for (const auto& c : captions_for_labels(l.content, l.style)) captions.insert(normalised(c.text));
  });
  EXPECT_EQ(clips, 3076);
  ASSERT_GT(captions.size(), 300u);
  const auto prompts = load_eval_prompts(std::string(EFFORT_SOURCE_DIR) + "/experiments/eval/selectivity_heldout.yaml");
  ASSERT_EQ(prompts.size(), 3u);
  for (const auto& p : prompts) {
    const std::string q = normalised(p.text);
    for (const auto& c : captions)
      EXPECT_EQ(c.find(q), std::string::npos) << "'" << p.text << "' is inside the caption '" << c << "'";
  }
  // The check itself: a training caption would be caught.
  EXPECT_TRUE(captions.count("a person walks forward"));
}

}  // namespace
}  // namespace effort
