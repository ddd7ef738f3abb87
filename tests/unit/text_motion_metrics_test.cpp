// The statistics of `effort eval standard`: FID against an independent implementation (T2M's
// formula with scipy.linalg.sqrtm, computed at test time by tests/eval/text_motion_reference.py),
// the eigen decomposition behind it, and R-precision, MM-Dist, Diversity, MultiModality and the
// interval against hand-computed values.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>

#include "framework/data/captions.h"
#include "framework/eval/frechet.h"
#include "framework/eval/text_motion_metrics.h"
#include "tests/test_support.h"

namespace effort {
namespace {

Embeddings rows_of(const YAML::Node& n) {
  Embeddings out;
  for (const auto& r : n) out.push_back(r.as<std::vector<float>>());
  return out;
}

TEST(Frechet, EigenDecompositionReconstructsTheMatrix) {
  Matrix a(2, 2);
  a.v = {2, 1, 1, 2};
  std::vector<double> values;
  Matrix vectors;
  symmetric_eigen(a, values, vectors);
  ASSERT_EQ(values.size(), 2u);
  EXPECT_NEAR(values[0], 1.0, 1e-14);
  EXPECT_NEAR(values[1], 3.0, 1e-14);
  // A 12 x 12 symmetric matrix: V diag(l) V^T gives it back and V is orthonormal.
  const int n = 12;
  Matrix b(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) b.at(i, j) = b.at(j, i) = std::sin(1.0 + 3 * i + 7 * j) + (i == j ? 2 : 0);
  symmetric_eigen(b, values, vectors);
  for (int k = 1; k < n; ++k) EXPECT_LE(values[k - 1], values[k]);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double back = 0, dot = 0;
      for (int k = 0; k < n; ++k)
        back += vectors.at(i, k) * values[k] * vectors.at(j, k), dot += vectors.at(k, i) * vectors.at(k, j);
      EXPECT_NEAR(back, b.at(i, j), 1e-12);
      EXPECT_NEAR(dot, i == j ? 1.0 : 0.0, 1e-12);
    }
}

TEST(Frechet, HandComputedCases) {
  // tr((diag(1, 4) diag(9, 1))^(1/2)) = sqrt(9) + sqrt(4).
  Matrix a(2, 2), b(2, 2);
  a.v = {1, 0, 0, 4};
  b.v = {9, 0, 0, 1};
  EXPECT_NEAR(trace_sqrt_product(a, b), 5.0, 1e-12);
  // Rows (0, 0), (2, 0), (0, 2), (2, 2): mean (1, 1), covariance (n - 1) 4/3 I.
  Gaussian g = fit_gaussian({{0, 0}, {2, 0}, {0, 2}, {2, 2}});
  EXPECT_NEAR(g.mean[0], 1.0, 1e-12);
  EXPECT_NEAR(g.cov.at(0, 0), 4.0 / 3, 1e-12);
  EXPECT_NEAR(g.cov.at(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(frechet_distance(g, g), 0.0, 1e-12);
  // The same set shifted by (3, 4): the distance is the squared shift.
  Gaussian h = fit_gaussian({{3, 4}, {5, 4}, {3, 6}, {5, 6}});
  EXPECT_NEAR(frechet_distance(g, h), 25.0, 1e-10);
  EXPECT_THROW(fit_gaussian({{1, 2}}), Error);
  EXPECT_THROW(fit_gaussian({{1, 2}, {1}}), Error);
  EXPECT_THROW(fit_gaussian({{1, 2}, {1, std::nanf("")}}), Error);
}

TEST(Frechet, MatchesScipy) {
  std::string out;
  ASSERT_EQ(test::run_command(
                "/usr/bin/python3 " + std::string(EFFORT_SOURCE_DIR) + "/tests/eval/text_motion_reference.py", &out),
            0)
      << "python3-scipy is needed for the reference values (tools/setup.sh --test installs it)\n"
      << out;
  std::istringstream in(out);
  int cases = 0;
  for (std::string line; std::getline(in, line);) {
    YAML::Node n = YAML::Load(line);
    if (!n["fid"]) continue;
    const double want = n["fid"].as<double>();
    EXPECT_NEAR(frechet_distance(fit_gaussian(rows_of(n["fid_a"])), fit_gaussian(rows_of(n["fid_b"]))), want,
                1e-7 * std::max(1.0, want));
    ++cases;
  }
  EXPECT_EQ(cases, 3);
}

TEST(TextMotionMetrics, RPrecisionMmDistDiversityByHand) {
  // 1-D embeddings. Text 0's nearest motion is its own; text 1's own motion is the farthest of
  // three; text 2's own is second.
  Embeddings texts = {{0}, {1}, {2}}, motions = {{0.1f}, {2.1f}, {1.1f}};
  auto rp = r_precision(texts, motions, {{0, 1, 2}}, 3);
  ASSERT_EQ(rp.size(), 3u);
  EXPECT_NEAR(rp[0], 1.0 / 3, 1e-12);
  EXPECT_NEAR(rp[1], 2.0 / 3, 1e-12);
  EXPECT_NEAR(rp[2], 1.0, 1e-12);
  EXPECT_NEAR(mm_distance(texts, motions, {0, 1, 2}), (0.1 + 1.1 + 0.9) / 3, 1e-6);
  EXPECT_NEAR(diversity(motions, {{0, 1}, {1, 2}}), (2.0 + 1.0) / 2, 1e-6);
  EXPECT_NEAR(embedding_distance({0, 3}, {4, 0}), 5.0, 1e-12);
  EXPECT_THROW(embedding_distance({0, 3}, {4}), Error);
  // Two captions of two motions each, 3 and 5 apart: every pair of a caption is its one pair.
  EXPECT_NEAR(multimodality({{{0}, {3}}, {{1}, {6}}}, 10, 1), 4.0, 1e-6);
  EXPECT_THROW(multimodality({{{0}}}, 10, 1), Error);
}

TEST(TextMotionMetrics, TiesCountAgainstTheTrueMatch) {
  // Text 0 (at 0) is as far from motion 1 (at -1) as from its own (at 1): rank 2, not 1. Text 1
  // (at -2) finds its own first.
  auto rp = r_precision({{0}, {-2}}, {{1}, {-1}}, {{0, 1}}, 2);
  EXPECT_NEAR(rp[0], 0.5, 1e-12);
  EXPECT_NEAR(rp[1], 1.0, 1e-12);
}

TEST(TextMotionMetrics, SharedCaptionGroupsAreTransitive) {
  // 0 and 2 share "b", 2 and 3 share "c": one group; 1 and 4 stand alone.
  auto g = shared_caption_groups({{"a", "b"}, {"x"}, {"b", "c"}, {"c"}, {}});
  EXPECT_EQ(g, (std::vector<size_t>{0, 1, 0, 0, 4}));
}

TEST(TextMotionMetrics, BatchesHaveDistinctKeysAndFullSize) {
  std::vector<std::string> keys;
  for (int i = 0; i < 132; ++i) keys.push_back("k" + std::to_string(i % 70));  // 70 captions, most shared by two clips
  auto batches = distinct_key_batches(keys, 32, 7);
  EXPECT_EQ(batches.size(), 4u);
  std::set<size_t> used;
  for (const auto& b : batches) {
    EXPECT_EQ(b.size(), 32u);
    std::set<std::string> in;
    for (size_t i : b) {
      in.insert(keys[i]);
      EXPECT_TRUE(used.insert(i).second) << "row " << i << " twice";
    }
    EXPECT_EQ(in.size(), b.size());
  }
  EXPECT_NE(distinct_key_batches(keys, 32, 8), batches);  // the seed draws other batches
  EXPECT_TRUE(distinct_key_batches({"a", "a", "a"}, 2, 1).empty());
  auto pairs = random_pairs(5, 300, 3);
  EXPECT_EQ(pairs.size(), 300u);
  for (const auto& [i, j] : pairs) EXPECT_TRUE(i != j && i < 5 && j < 5);
  EXPECT_TRUE(random_pairs(1, 10, 3).empty());
}

TEST(TextMotionMetrics, IntervalIsStudentsT) {
  // mean 2, sample sd 1: t_{0.975, 2} = 4.302653 times 1 / sqrt(3) (scipy.stats.t.ppf(0.975, 2)).
  Interval i = interval95({1, 2, 3});
  EXPECT_NEAR(i.mean, 2.0, 1e-12);
  EXPECT_NEAR(i.sd, 1.0, 1e-12);
  EXPECT_NEAR(i.half, 4.302652729749464 / std::sqrt(3.0), 1e-10);
  EXPECT_EQ(i.n, 3);
  EXPECT_EQ(interval95({}).n, 0);
}

}  // namespace
}  // namespace effort
