#pragma once
// CLIP's byte-level BPE tokeniser, reimplemented from its published description: lower-cased
// text with whitespace collapsed, split by CLIP's pattern, bytes mapped to unicode, merges from
// bpe_simple_vocab_16e6.txt.gz applied, "</w>" marking word ends, <|startoftext|> = 49406 and
// <|endoftext|> = 49407, padded with 0 or cut to the context length.
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

namespace effort {

class ClipTokenizer {
 public:
  /// Reads the gzip merges file (a version line, then "a b" per line).
  explicit ClipTokenizer(const std::string& merges_path);
  /// Token ids without start/end tokens.
  std::vector<int64_t> encode(const std::string& text) const;
  /// [start, ids..., end] padded with 0 (or cut, keeping the end token) to `context`.
  std::vector<int64_t> tokenize(const std::string& text, int context = 77) const;
  int64_t start_token() const { return start_; }
  int64_t end_token() const { return end_; }
  size_t vocab_size() const { return vocab_.size(); }

 private:
  std::vector<std::string> bpe(const std::string& token) const;
  std::vector<std::string> byte_unicode_;  // byte -> UTF-8 of its unicode stand-in
  std::unordered_map<std::string, int64_t> vocab_;
  std::map<std::pair<std::string, std::string>, int> ranks_;
  int64_t start_ = 0, end_ = 0;
};

}  // namespace effort
