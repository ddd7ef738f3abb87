#include "framework/eval/text_motion_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "framework/core/error.h"
#include "framework/eval/spearman.h"

namespace effort {

double embedding_distance(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size())
    throw Error(ErrorCode::kInvalidArgument, "embeddings",
                "dimensions " + std::to_string(a.size()) + " and " + std::to_string(b.size()));
  double s = 0;
  for (size_t k = 0; k < a.size(); ++k) s += (static_cast<double>(a[k]) - b[k]) * (static_cast<double>(a[k]) - b[k]);
  return std::sqrt(s);
}

std::vector<std::vector<size_t>> distinct_key_batches(const std::vector<std::string>& keys, int size, uint64_t seed) {
  if (size < 1) throw Error(ErrorCode::kInvalidArgument, "r-precision", "batch size must be at least 1");
  std::vector<size_t> order(keys.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::vector<size_t>> open, full;
  std::vector<std::set<std::string>> open_keys;
  for (size_t i : order) {
    size_t b = 0;
    while (b < open.size() && open_keys[b].count(keys[i])) ++b;
    if (b == open.size()) open.emplace_back(), open_keys.emplace_back();
    open[b].push_back(i);
    open_keys[b].insert(keys[i]);
    if (static_cast<int>(open[b].size()) == size) {
      full.push_back(std::move(open[b]));
      open.erase(open.begin() + static_cast<long>(b));
      open_keys.erase(open_keys.begin() + static_cast<long>(b));
    }
  }
  return full;
}

std::vector<double> r_precision(const Embeddings& texts, const Embeddings& motions,
                                const std::vector<std::vector<size_t>>& batches, int k) {
  if (texts.size() != motions.size())
    throw Error(ErrorCode::kInvalidArgument, "r-precision",
                std::to_string(texts.size()) + " texts for " + std::to_string(motions.size()) + " motions");
  std::vector<double> hits(static_cast<size_t>(std::max(k, 0)), 0.0);
  size_t rows = 0;
  for (const auto& batch : batches)
    for (size_t i : batch) {
      if (i >= texts.size())
        throw Error(ErrorCode::kInvalidArgument, "r-precision",
                    "batch row " + std::to_string(i) + " of " + std::to_string(texts.size()));
      const double own = embedding_distance(texts[i], motions[i]);
      int rank = 1;
      for (size_t j : batch)
        if (j != i && embedding_distance(texts[i], motions[j]) <= own) ++rank;
      for (int r = rank; r <= k; ++r) hits[static_cast<size_t>(r - 1)] += 1;
      ++rows;
    }
  for (double& h : hits) h = rows ? h / static_cast<double>(rows) : 0.0;
  return hits;
}

double mm_distance(const Embeddings& texts, const Embeddings& motions, const std::vector<size_t>& rows) {
  if (rows.empty()) return 0;
  double s = 0;
  for (size_t i : rows) s += embedding_distance(texts.at(i), motions.at(i));
  return s / static_cast<double>(rows.size());
}

std::vector<std::pair<size_t, size_t>> random_pairs(size_t n, int count, uint64_t seed) {
  std::vector<std::pair<size_t, size_t>> pairs;
  if (n < 2) return pairs;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  while (static_cast<int>(pairs.size()) < count) {
    size_t i = pick(rng), j = pick(rng);
    if (i != j) pairs.push_back({i, j});
  }
  return pairs;
}

double diversity(const Embeddings& motions, const std::vector<std::pair<size_t, size_t>>& pairs) {
  if (pairs.empty()) return 0;
  double s = 0;
  for (const auto& [i, j] : pairs) s += embedding_distance(motions.at(i), motions.at(j));
  return s / static_cast<double>(pairs.size());
}

double multimodality(const std::vector<Embeddings>& groups, int pairs_per_caption, uint64_t seed) {
  if (groups.empty()) return 0;
  double s = 0;
  for (size_t c = 0; c < groups.size(); ++c) {
    if (groups[c].size() < 2)
      throw Error(ErrorCode::kInvalidArgument, "multimodality", "a caption needs at least 2 motions");
    s += diversity(groups[c], random_pairs(groups[c].size(), pairs_per_caption, seed * 1000003u + c));
  }
  return s / static_cast<double>(groups.size());
}

Interval interval95(const std::vector<double>& values) {
  Interval r;
  r.n = static_cast<int>(values.size());
  if (values.empty()) return r;
  for (double v : values) r.mean += v;
  r.mean /= r.n;
  if (r.n < 2) {
    r.half = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  double var = 0;
  for (double v : values) var += (v - r.mean) * (v - r.mean);
  r.sd = std::sqrt(var / (r.n - 1));
  r.half = student_t_quantile(0.975, r.n - 1) * r.sd / std::sqrt(static_cast<double>(r.n));
  return r;
}

}  // namespace effort
