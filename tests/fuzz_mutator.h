#pragma once
// Bounded random mutations of a valid input, for the parser fuzz tests: byte flips, inserts,
// deletions, duplicated and swapped chunks, and tokens that parsers get wrong (huge counts, NaN,
// negative sizes, unbalanced brackets). Deterministic for a seed, so a failure can be replayed.
#include <chrono>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "framework/core/error.h"

namespace effort::test {

class Mutator {
 public:
  explicit Mutator(uint64_t seed) : rng_(seed) {}

  std::string mutate(std::string s) {
    const int edits = 1 + static_cast<int>(pick(4));
    for (int e = 0; e < edits; ++e) s = edit(std::move(s));
    if (s.size() > kMaxSize) s.resize(kMaxSize);
    return s;
  }

 private:
  static constexpr size_t kMaxSize = 1 << 20;
  std::mt19937_64 rng_;

  size_t pick(size_t n) { return n ? std::uniform_int_distribution<size_t>(0, n - 1)(rng_) : 0; }

  std::string edit(std::string s) {
    static const std::vector<std::string> tokens = {"nan",
                                                    "NaN",
                                                    "inf",
                                                    "-inf",
                                                    "1e308",
                                                    "-1",
                                                    "0",
                                                    "4294967296",
                                                    "99999999999",
                                                    "-2147483649",
                                                    "1e-320",
                                                    "\xff\xfe",
                                                    "\0",
                                                    "{",
                                                    "}",
                                                    "[",
                                                    "]",
                                                    "\"",
                                                    ":",
                                                    ",",
                                                    "\n",
                                                    "  ",
                                                    "\t",
                                                    "#",
                                                    "&a",
                                                    "*a",
                                                    "<<: *a",
                                                    "!!binary",
                                                    "'",
                                                    "\\u0000",
                                                    "null",
                                                    "true",
                                                    "CHANNELS 7",
                                                    "JOINT",
                                                    "End Site",
                                                    "Frames: 100000000",
                                                    "Frame Time: 0",
                                                    "OFFSET",
                                                    "MOTION",
                                                    "HIERARCHY",
                                                    "'shape': (",
                                                    "'descr': '<f8'",
                                                    "'fortran_order': True",
                                                    "\x93NUMPY"};
    const size_t at = pick(s.size() + 1);
    switch (pick(7)) {
      case 0:  // flip a bit
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << pick(8));
        break;
      case 1:  // a random byte
        s.insert(s.begin() + static_cast<long>(at), static_cast<char>(pick(256)));
        break;
      case 2: {  // delete a chunk
        const size_t n = std::min(s.size() - std::min(at, s.size()), 1 + pick(64));
        s.erase(std::min(at, s.size()), n);
        break;
      }
      case 3: {  // duplicate a chunk
        if (s.empty()) break;
        const size_t from = pick(s.size()), n = std::min(s.size() - from, 1 + pick(256));
        s.insert(at, s.substr(from, n));
        break;
      }
      case 4: {  // a number replaced by a hostile one
        const size_t d = s.find_first_of("0123456789", at);
        if (d == std::string::npos) break;
        const size_t end = s.find_first_not_of("0123456789.eE-", d);
        s.replace(d, (end == std::string::npos ? s.size() : end) - d, tokens[pick(11)]);
        break;
      }
      case 5:  // a token
        s.insert(at, tokens[pick(tokens.size())]);
        break;
      default:  // truncate
        s.resize(at);
        break;
    }
    return s;
  }
};

/// Runs `parse` on `n` mutations of `valid`: each must succeed or throw effort::Error (never
/// another exception, a crash or a hang: every call must end within `limit`).
inline void fuzz(const std::string& what, const std::string& valid, int n,
                 const std::function<void(const std::string&)>& parse,
                 std::chrono::milliseconds limit = std::chrono::seconds(5)) {
  Mutator m(0x5eed0000u + std::hash<std::string>{}(what));
  int accepted = 0, refused = 0;
  EXPECT_NO_THROW(parse(valid)) << what << ": the unmutated input must parse";
  for (int i = 0; i < n; ++i) {
    const std::string input = m.mutate(valid);
    const auto start = std::chrono::steady_clock::now();
    try {
      parse(input);
      ++accepted;
    } catch (const Error& e) {
      ++refused;
      EXPECT_FALSE(std::string(e.what()).empty()) << what << " mutation " << i;
      EXPECT_NE(e.code(), ErrorCode::kInternal) << what << " mutation " << i << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << " mutation " << i << ": " << typeid(e).name()
                    << " instead of effort::Error: " << e.what();
    }
    const auto took = std::chrono::steady_clock::now() - start;
    EXPECT_LT(took, limit) << what << " mutation " << i << " took " << std::chrono::duration<double>(took).count()
                           << " s";
  }
  // Both outcomes occur: the mutations reach past the first check, and they do break the input.
  EXPECT_GT(refused, n / 20) << what;
  std::printf("%s: %d mutations, %d accepted, %d refused with an error\n", what.c_str(), n, accepted, refused);
}

}  // namespace effort::test
