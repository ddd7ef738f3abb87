#include "framework/data/captions.h"

#include <cstdio>
#include <map>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {

namespace {

// A phrase is a list of (word, POS, lemma) triples, so that captions and their tokens agree.
struct Word {
  std::string word, pos, lemma;
};
using Phrase = std::vector<Word>;

Phrase words(const std::string& text, const std::string& pos) {
  Phrase p;
  for (const auto& w : split(text, ' '))
    if (!w.empty()) p.push_back({w, pos, w});
  return p;
}

// The verb phrase of each content label; the first word is the verb, lemma given.
struct Action {
  std::string verb, lemma, rest;  // "waves", "wave", "their left hand"
};

const std::map<std::string, Action>& actions() {
  static const std::map<std::string, Action> a = {
      {"walk", {"walks", "walk", "forward"}},
      {"run", {"runs", "run", "forward"}},
      {"dash", {"dashes", "dash", "forward"}},
      {"walk-back", {"walks", "walk", "backwards"}},
      {"walk-left", {"walks", "walk", "to the left"}},
      {"walk-right", {"walks", "walk", "to the right"}},
      {"walk-turn-left", {"walks", "walk", "and turns left"}},
      {"walk-turn-right", {"walks", "walk", "and turns right"}},
      {"bow", {"bows", "bow", ""}},
      {"bye", {"waves", "wave", "goodbye"}},
      {"byebye", {"waves", "wave", "goodbye with both hands"}},
      {"guide", {"gestures", "gesture", "to guide someone"}},
      {"respond", {"responds", "respond", "with a gesture"}},
      {"call", {"beckons", "beckon", "someone over"}},
      {"punch", {"punches", "punch", "forward"}},
      {"kick", {"kicks", "kick", "forward"}},
      {"slash", {"slashes", "slash", "with a sword"}},
      {"dance-long", {"dances", "dance", ""}},
      {"dance-short", {"dances", "dance", "briefly"}},
      {"wave-both-hands", {"waves", "wave", "both hands"}},
      {"wave-left-hand", {"waves", "wave", "their left hand"}},
      {"wave-right-hand", {"waves", "wave", "their right hand"}},
      {"raise-up-both-hands", {"raises", "raise", "both hands"}},
      {"raise-up-left-hand", {"raises", "raise", "their left hand"}},
      {"raise-up-right-hand", {"raises", "raise", "their right hand"}},
  };
  return a;
}

// Style label -> (adverb phrase, adjective). "normal" has neither.
struct Manner {
  std::string adverb, adjective;
};

const std::map<std::string, Manner>& manners() {
  static const std::map<std::string, Manner> m = {
      {"normal", {"", ""}},
      {"happy", {"happily", "happy"}},
      {"sad", {"sadly", "sad"}},
      {"angry", {"angrily", "angry"}},
      {"proud", {"proudly", "proud"}},
      {"not-confident", {"hesitantly", "timid"}},
      {"masculinity", {"in a masculine way", "masculine"}},
      {"masculine", {"in a masculine way", "masculine"}},
      {"feminine", {"in a feminine way", "feminine"}},
      {"childish", {"playfully", "childish"}},
      {"youthful", {"youthfully", "young"}},
      {"old", {"stiffly like an old person", "old"}},
      {"elderly", {"stiffly like an elderly person", "elderly"}},
      {"tired", {"tiredly", "tired"}},
      {"exhausted", {"wearily", "exhausted"}},
      {"active", {"energetically", "energetic"}},
      {"musical", {"rhythmically", "musical"}},
      {"giant", {"heavily like a giant", "giant"}},
      {"chimpira", {"with a swagger", "swaggering"}},
  };
  return m;
}

const std::map<std::string, std::string>& tags() {
  static const std::map<std::string, std::string> t = {
      {"a", "DET"},      {"an", "DET"},       {"the", "DET"},      {"their", "DET"},     {"both", "DET"},
      {"with", "ADP"},   {"to", "ADP"},       {"like", "ADP"},     {"in", "ADP"},        {"over", "ADP"},
      {"and", "CCONJ"},  {"someone", "PRON"}, {"forward", "ADV"},  {"backwards", "ADV"}, {"left", "ADJ"},
      {"right", "ADJ"},  {"goodbye", "NOUN"}, {"briefly", "ADV"},  {"way", "NOUN"},      {"person", "NOUN"},
      {"man", "NOUN"},   {"hand", "NOUN"},    {"hands", "NOUN"},   {"sword", "NOUN"},    {"gesture", "NOUN"},
      {"guide", "VERB"}, {"turns", "VERB"},   {"swagger", "NOUN"}, {"giant", "NOUN"},
  };
  return t;
}

Phrase tagged(const std::string& text) {
  Phrase p;
  for (const auto& w : split(text, ' ')) {
    if (w.empty()) continue;
    auto it = tags().find(w);
    std::string pos = it != tags().end() ? it->second : (ends_with(w, "ly") ? "ADV" : "NOUN");
    std::string lemma = w;
    if (w == "turns") lemma = "turn";
    if (w == "hands") lemma = "hand";
    p.push_back({w, pos, lemma});
  }
  return p;
}

Caption make(const Phrase& p) {
  Caption c;
  for (const auto& w : p) {
    c.text += (c.text.empty() ? "" : " ") + w.word;
    c.tokens.push_back(w.lemma + "/" + w.pos);
  }
  c.text += ".";
  return c;
}

Phrase operator+(Phrase a, const Phrase& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

std::string Caption::line() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, "#%.1f#%.1f", start, end);
  return text + "#" + join(tokens, " ") + buf;
}

std::vector<Caption> captions_for_labels(const std::string& content, const std::string& style) {
  Action act;
  auto a = actions().find(content);
  if (a != actions().end())
    act = a->second;
  else {
    std::string t = content;
    for (auto& ch : t)
      if (ch == '-' || ch == '_') ch = ' ';
    act = {"performs", "perform", "a " + t + " motion"};
  }
  Manner man;
  auto m = manners().find(style);
  if (m != manners().end())
    man = m->second;
  else {
    std::string t = style;
    for (auto& ch : t)
      if (ch == '-' || ch == '_') ch = ' ';
    man = {"in a " + t + " way", t};
  }
  Phrase verb{{act.verb, "VERB", act.lemma}};
  Phrase rest = tagged(act.rest);
  Phrase adv = tagged(man.adverb);
  Phrase adj = words(man.adjective, "ADJ");
  std::vector<Caption> out;
  out.push_back(make(tagged("a person") + verb + rest + adv));
  if (!man.adjective.empty()) {
    const char* article = std::string("aeiou").find(man.adjective[0]) != std::string::npos ? "an" : "a";
    out.push_back(make(tagged(article) + adj + tagged("person") + verb + rest));
    out.push_back(make(tagged("someone") + verb + rest + tagged(std::string("in ") + article) + adj + tagged("way")));
  } else {
    out.push_back(make(tagged("someone") + verb + rest));
    out.push_back(make(tagged("the person") + verb + rest));
  }
  return out;
}

std::vector<size_t> shared_caption_groups(const std::vector<std::vector<std::string>>& captions) {
  std::vector<size_t> parent(captions.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = i;
  auto root = [&](size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::map<std::string, size_t> first;  // caption text -> a motion that has it
  for (size_t i = 0; i < captions.size(); ++i)
    for (const auto& c : captions[i]) {
      auto [it, fresh] = first.emplace(c, i);
      if (fresh) continue;
      const size_t a = root(i), b = root(it->second);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<size_t> group(captions.size());
  for (size_t i = 0; i < group.size(); ++i) group[i] = root(i);
  return group;
}

Caption parse_caption_line(const std::string& line, const std::string& where) {
  auto parts = split(line, '#');
  if (parts.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, where, "caption line must look like text#tokens#start#end");
  Caption c;
  c.text = trim(parts[0]);
  if (c.text.empty()) throw Error(ErrorCode::kInvalidArgument, where, "empty caption");
  for (const auto& t : split(parts[1], ' '))
    if (!t.empty()) c.tokens.push_back(t);
  if (parts.size() >= 4) {
    auto num = [&](const std::string& s) {
      std::string t = trim(s);
      if (t.empty() || t == "nan") return 0.0;
      return parse_double(t, where + ": caption time");
    };
    c.start = num(parts[2]);
    c.end = num(parts[3]);
  }
  return c;
}

}  // namespace effort
