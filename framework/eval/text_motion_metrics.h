#pragma once
// The text-to-motion quality statistics of Guo et al. 2022 (the T2M evaluation every later paper
// reports, the EMA paper's Table S3 included), on embeddings from a motion-text evaluator:
// R-precision, MM-Dist, Diversity and MultiModality, with the 95 % interval over repeats.
// Torch-free: embeddings are plain float vectors.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace effort {

using Embeddings = std::vector<std::vector<float>>;

/// Euclidean distance of two embeddings of the same dimension.
double embedding_distance(const std::vector<float>& a, const std::vector<float>& b);

/// Random batches of `size` rows whose keys are pairwise distinct: captions shared by several
/// motions (Bandai's are written from labels) would otherwise make a batch's true match
/// ambiguous. Rows are shuffled with `seed` and placed greedily; rows left over and the last
/// incomplete batch are dropped, as T2M drops its last incomplete batch.
std::vector<std::vector<size_t>> distinct_key_batches(const std::vector<std::string>& keys, int size, uint64_t seed);

/// R-precision top-1 .. top-`k`: for each row i of each batch, whether motion i is among the
/// `j` motions of the batch nearest to text i (j = 1 .. k); ties count against it. The share of
/// rows over all batches, per j.
std::vector<double> r_precision(const Embeddings& texts, const Embeddings& motions,
                                const std::vector<std::vector<size_t>>& batches, int k = 3);

/// MM-Dist: the mean distance between each text and its own motion over `rows`.
double mm_distance(const Embeddings& texts, const Embeddings& motions, const std::vector<size_t>& rows);

/// `count` random pairs (i, j), i != j, of `n` rows, drawn with `seed` (with replacement: test
/// sets here are smaller than T2M's 300 distinct picks).
std::vector<std::pair<size_t, size_t>> random_pairs(size_t n, int count, uint64_t seed);

/// Diversity: the mean distance over `pairs` of motions.
double diversity(const Embeddings& motions, const std::vector<std::pair<size_t, size_t>>& pairs);

/// MultiModality: per caption, the mean distance of `pairs_per_caption` random pairs of the
/// motions generated for it (T2M's 10), averaged over captions. `groups[c]` holds caption c's
/// motions (at least 2 each).
double multimodality(const std::vector<Embeddings>& groups, int pairs_per_caption, uint64_t seed);

/// A statistic over independent draws (sampling seeds, training seeds): the mean and the half-width
/// of its Student-t 95 % interval, t_{0.975, n-1} s / sqrt(n) with the sample sd s. T2M's
/// 1.96 sigma / sqrt(n) with the population sigma is about 9x too narrow at n = 2; with one draw
/// there is no interval (half NaN, null in JSON). `sd` is s (0 for fewer than 2).
struct Interval {
  double mean = 0, half = 0, sd = 0;
  int n = 0;
};
Interval interval95(const std::vector<double>& values);

}  // namespace effort
