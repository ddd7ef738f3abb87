#include "plugins/text/clip/clip_tokenizer.h"

#include <zlib.h>

#include <clocale>
#include <cstring>
#include <cwctype>
#include <limits>
#include <set>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {

namespace {

std::string utf8(uint32_t cp) {
  std::string s;
  if (cp < 0x80)
    s += static_cast<char>(cp);
  else if (cp < 0x800) {
    s += static_cast<char>(0xC0 | (cp >> 6));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    s += static_cast<char>(0xE0 | (cp >> 12));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    s += static_cast<char>(0xF0 | (cp >> 18));
    s += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (cp & 0x3F));
  }
  return s;
}

/// Decodes UTF-8 into code points (invalid bytes become U+FFFD).
std::vector<uint32_t> codepoints(const std::string& s) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < s.size();) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (len == 0 || i + len > s.size()) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    uint32_t cp = len == 1 ? c : len == 2 ? c & 0x1F : len == 3 ? c & 0x0F : c & 0x07;
    for (int k = 1; k < len; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
    out.push_back(cp);
    i += len;
  }
  return out;
}

bool is_letter(uint32_t cp) {
  if (cp < 0x80) return std::isalpha(static_cast<int>(cp));
  return std::iswalpha(static_cast<wint_t>(cp));
}
bool is_number(uint32_t cp) {
  if (cp < 0x80) return std::isdigit(static_cast<int>(cp));
  return std::iswdigit(static_cast<wint_t>(cp));
}
bool is_space(uint32_t cp) {
  return cp < 0x80 ? std::isspace(static_cast<int>(cp)) : std::iswspace(static_cast<wint_t>(cp));
}

std::string read_gzip(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) throw Error(ErrorCode::kNotFound, path, "cannot open the CLIP BPE vocabulary");
  std::string out;
  char buf[1 << 16];
  int n;
  while ((n = gzread(f, buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(n));
  int err = 0;
  const char* msg = gzerror(f, &err);
  gzclose(f);
  if (n < 0 || (err != Z_OK && err != Z_STREAM_END))
    throw Error(ErrorCode::kInvalidArgument, path, std::string("corrupt gzip: ") + msg);
  return out;
}

std::string unescape_html(std::string s) {
  static const std::pair<const char*, const char*> ents[] = {{"&amp;", "&"},   {"&lt;", "<"},  {"&gt;", ">"},
                                                             {"&quot;", "\""}, {"&#39;", "'"}, {"&#x27;", "'"}};
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& [from, to] : ents) {
      size_t pos;
      while ((pos = s.find(from)) != std::string::npos) s.replace(pos, std::strlen(from), to);
    }
  return s;
}

}  // namespace

ClipTokenizer::ClipTokenizer(const std::string& path) {
  std::setlocale(LC_CTYPE, "C.UTF-8");
  // bytes_to_unicode: printable bytes stand for themselves, the others map to 256 + n.
  std::vector<int> bs;
  for (int b = '!'; b <= '~'; ++b) bs.push_back(b);
  for (int b = 0xA1; b <= 0xAC; ++b) bs.push_back(b);
  for (int b = 0xAE; b <= 0xFF; ++b) bs.push_back(b);
  std::vector<uint32_t> cs(bs.begin(), bs.end());
  std::set<int> have(bs.begin(), bs.end());
  int n = 0;
  for (int b = 0; b < 256; ++b)
    if (!have.count(b)) {
      bs.push_back(b);
      cs.push_back(256 + n++);
    }
  byte_unicode_.resize(256);
  for (size_t i = 0; i < bs.size(); ++i) byte_unicode_[bs[i]] = utf8(cs[i]);

  std::string text = read_gzip(path);
  auto lines = split(text, '\n');
  const size_t kMerges = 49152 - 256 - 2;
  if (lines.size() < kMerges + 1)
    throw Error(ErrorCode::kInvalidArgument, path, "expected at least " + std::to_string(kMerges) + " merges");
  std::vector<std::string> vocab;
  for (int b : bs) vocab.push_back(byte_unicode_[b]);
  for (int b : bs) vocab.push_back(byte_unicode_[b] + "</w>");
  for (size_t i = 1; i <= kMerges; ++i) {
    auto sp = lines[i].find(' ');
    if (sp == std::string::npos)
      throw Error(ErrorCode::kInvalidArgument, path + ":" + std::to_string(i + 1), "malformed merge line");
    std::string a = lines[i].substr(0, sp), b = lines[i].substr(sp + 1);
    ranks_[{a, b}] = static_cast<int>(i - 1);
    vocab.push_back(a + b);
  }
  vocab.push_back("<|startoftext|>");
  vocab.push_back("<|endoftext|>");
  for (size_t i = 0; i < vocab.size(); ++i) vocab_[vocab[i]] = static_cast<int64_t>(i);
  start_ = vocab_.at("<|startoftext|>");
  end_ = vocab_.at("<|endoftext|>");
}

std::vector<std::string> ClipTokenizer::bpe(const std::string& token) const {
  std::vector<std::string> word;
  for (uint32_t cp : codepoints(token)) word.push_back(utf8(cp));
  if (word.empty()) return {};
  word.back() += "</w>";
  while (word.size() > 1) {
    int best = std::numeric_limits<int>::max();
    size_t at = 0;
    for (size_t i = 0; i + 1 < word.size(); ++i) {
      auto it = ranks_.find({word[i], word[i + 1]});
      if (it != ranks_.end() && it->second < best) {
        best = it->second;
        at = i;
      }
    }
    if (best == std::numeric_limits<int>::max()) break;
    const std::string a = word[at], b = word[at + 1];
    std::vector<std::string> merged;
    for (size_t i = 0; i < word.size();) {
      if (i + 1 < word.size() && word[i] == a && word[i + 1] == b) {
        merged.push_back(a + b);
        i += 2;
      } else
        merged.push_back(word[i++]);
    }
    word.swap(merged);
  }
  return word;
}

std::vector<int64_t> ClipTokenizer::encode(const std::string& raw) const {
  // basic_clean (without ftfy) + whitespace_clean + lower.
  std::string text = unescape_html(raw);
  std::vector<uint32_t> cps;
  bool space = false;
  for (uint32_t cp : codepoints(text)) {
    if (is_space(cp)) {
      space = !cps.empty();
      continue;
    }
    if (space) {
      cps.push_back(' ');
      space = false;
    }
    cps.push_back(cp < 0x80 ? static_cast<uint32_t>(std::tolower(static_cast<int>(cp)))
                            : static_cast<uint32_t>(std::towlower(static_cast<wint_t>(cp))));
  }
  std::vector<int64_t> ids;
  auto emit = [&](const std::vector<uint32_t>& piece) {
    std::string bytes;
    for (uint32_t cp : piece) bytes += utf8(cp);
    std::string mapped;
    for (unsigned char c : bytes) mapped += byte_unicode_[c];
    for (const auto& p : bpe(mapped)) ids.push_back(vocab_.at(p));
  };
  auto starts = [&](size_t i, const std::string& lit) {
    if (i + lit.size() > cps.size()) return false;
    for (size_t k = 0; k < lit.size(); ++k)
      if (cps[i + k] != static_cast<unsigned char>(lit[k])) return false;
    return true;
  };
  for (size_t i = 0; i < cps.size();) {
    if (is_space(cps[i])) {
      ++i;
      continue;
    }
    bool special = false;
    for (const char* lit : {"<|startoftext|>", "<|endoftext|>"})
      if (starts(i, lit)) {
        ids.push_back(vocab_.at(lit));
        i += std::strlen(lit);
        special = true;
        break;
      }
    if (special) continue;
    bool contraction = false;
    for (const char* c : {"'s", "'t", "'re", "'ve", "'m", "'ll", "'d"})
      if (starts(i, c)) {
        emit(std::vector<uint32_t>(cps.begin() + static_cast<long>(i),
                                   cps.begin() + static_cast<long>(i + std::strlen(c))));
        i += std::strlen(c);
        contraction = true;
        break;
      }
    if (contraction) continue;
    size_t j = i + 1;
    if (is_letter(cps[i])) {
      while (j < cps.size() && is_letter(cps[j])) ++j;
    } else if (is_number(cps[i])) {
      // one digit per piece
    } else {
      while (j < cps.size() && !is_space(cps[j]) && !is_letter(cps[j]) && !is_number(cps[j])) ++j;
    }
    emit(std::vector<uint32_t>(cps.begin() + static_cast<long>(i), cps.begin() + static_cast<long>(j)));
    i = j;
  }
  return ids;
}

std::vector<int64_t> ClipTokenizer::tokenize(const std::string& text, int context) const {
  std::vector<int64_t> ids{start_};
  for (int64_t id : encode(text)) ids.push_back(id);
  ids.push_back(end_);
  if (static_cast<int>(ids.size()) > context) {
    ids.resize(context);
    ids.back() = end_;
  }
  ids.resize(context, 0);
  return ids;
}

}  // namespace effort
