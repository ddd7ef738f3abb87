#include "framework/eval/frechet.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "framework/core/error.h"

namespace effort {

namespace {

/// The per-dimension mean of at least 2 finite rows of one dimension; an Error names what is wrong.
std::vector<double> checked_mean(const std::vector<std::vector<float>>& x, const std::string& what) {
  if (x.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, "fid",
                "at least 2 " + what + " are needed, got " + std::to_string(x.size()));
  const size_t d = x[0].size();
  if (d == 0) throw Error(ErrorCode::kInvalidArgument, "fid", what + " of dimension 0");
  std::vector<double> mean(d, 0.0);
  for (const auto& row : x) {
    if (row.size() != d)
      throw Error(ErrorCode::kInvalidArgument, "fid",
                  what + " of dimensions " + std::to_string(d) + " and " + std::to_string(row.size()));
    for (size_t k = 0; k < d; ++k) {
      if (!std::isfinite(row[k]))
        throw Error(ErrorCode::kInvalidArgument, "fid", "one of the " + what + " is not finite");
      mean[k] += row[k];
    }
  }
  for (double& m : mean) m /= static_cast<double>(x.size());
  return mean;
}

}  // namespace

Gaussian fit_gaussian(const std::vector<std::vector<float>>& x) {
  Gaussian g;
  g.mean = checked_mean(x, "embeddings");
  const size_t d = g.mean.size();
  const double n = static_cast<double>(x.size());
  const int di = static_cast<int>(d);
  g.cov = Matrix(di, di);
  std::vector<double> c(d);
  for (const auto& row : x) {
    for (size_t k = 0; k < d; ++k) c[k] = row[k] - g.mean[k];
    for (int i = 0; i < di; ++i)
      for (int j = i; j < di; ++j) g.cov.at(i, j) += c[i] * c[j];
  }
  for (int i = 0; i < di; ++i)
    for (int j = i; j < di; ++j) g.cov.at(j, i) = g.cov.at(i, j) /= (n - 1);
  return g;
}

void symmetric_eigen(const Matrix& a_in, std::vector<double>& values, Matrix& vectors) {
  if (a_in.rows != a_in.cols) throw Error(ErrorCode::kInvalidArgument, "eigen", "the matrix is not square");
  const int n = a_in.rows;
  Matrix a = a_in;
  vectors = Matrix(n, n);
  for (int i = 0; i < n; ++i) vectors.at(i, i) = 1;
  double scale = 0;
  for (double x : a.v) scale = std::max(scale, std::fabs(x));
  for (int sweep = 0; sweep < 100 && scale > 0; ++sweep) {
    double off = 0;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) off += a.at(p, q) * a.at(p, q);
    if (std::sqrt(off) <= 1e-15 * scale * n) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        const double apq = a.at(p, q);
        if (std::fabs(apq) <= 1e-300) continue;
        // The rotation that zeroes a(p, q) (Golub and Van Loan, Algorithm 8.4.1).
        const double tau = (a.at(q, q) - a.at(p, p)) / (2 * apq);
        const double t = (tau >= 0 ? 1.0 : -1.0) / (std::fabs(tau) + std::sqrt(1 + tau * tau));
        const double c = 1 / std::sqrt(1 + t * t), s = t * c;
        for (int k = 0; k < n; ++k) {
          const double akp = a.at(k, p), akq = a.at(k, q);
          a.at(k, p) = c * akp - s * akq;
          a.at(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {
          const double apk = a.at(p, k), aqk = a.at(q, k);
          a.at(p, k) = c * apk - s * aqk;
          a.at(q, k) = s * apk + c * aqk;
        }
        for (int k = 0; k < n; ++k) {
          const double vkp = vectors.at(k, p), vkq = vectors.at(k, q);
          vectors.at(k, p) = c * vkp - s * vkq;
          vectors.at(k, q) = s * vkp + c * vkq;
        }
      }
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int i, int j) { return a.at(i, i) < a.at(j, j); });
  values.resize(n);
  Matrix sorted(n, n);
  for (int k = 0; k < n; ++k) {
    values[k] = a.at(order[k], order[k]);
    for (int i = 0; i < n; ++i) sorted.at(i, k) = vectors.at(i, order[k]);
  }
  vectors = std::move(sorted);
}

namespace {

Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c(a.rows, b.cols);
  for (int i = 0; i < a.rows; ++i)
    for (int k = 0; k < a.cols; ++k) {
      const double aik = a.at(i, k);
      if (aik == 0) continue;
      for (int j = 0; j < b.cols; ++j) c.at(i, j) += aik * b.at(k, j);
    }
  return c;
}

}  // namespace

double trace_sqrt_product(const Matrix& a, const Matrix& b) {
  if (a.rows != a.cols || b.rows != b.cols || a.rows != b.rows)
    throw Error(ErrorCode::kInvalidArgument, "fid", "covariances of different shapes");
  const int n = a.rows;
  std::vector<double> values;
  Matrix vectors;
  symmetric_eigen(a, values, vectors);
  // A^(1/2) = V diag(sqrt(l)) V^T
  Matrix root(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double s = 0;
      for (int k = 0; k < n; ++k) s += vectors.at(i, k) * std::sqrt(std::max(0.0, values[k])) * vectors.at(j, k);
      root.at(i, j) = s;
    }
  Matrix m = multiply(multiply(root, b), root);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) m.at(i, j) = m.at(j, i) = 0.5 * (m.at(i, j) + m.at(j, i));
  symmetric_eigen(m, values, vectors);
  double t = 0;
  for (double l : values) t += std::sqrt(std::max(0.0, l));
  return t;
}

double frechet_distance(const Gaussian& a, const Gaussian& b) {
  if (a.mean.size() != b.mean.size())
    throw Error(ErrorCode::kInvalidArgument, "fid", "embeddings of different dimensions");
  double d = 0;
  for (size_t k = 0; k < a.mean.size(); ++k) d += (a.mean[k] - b.mean[k]) * (a.mean[k] - b.mean[k]);
  for (int k = 0; k < a.cov.rows; ++k) d += a.cov.at(k, k) + b.cov.at(k, k);
  return d - 2 * trace_sqrt_product(a.cov, b.cov);
}

FeatureScale feature_scale(const std::vector<std::vector<float>>& reference) {
  FeatureScale s;
  s.mean = checked_mean(reference, "descriptors");
  const size_t d = s.mean.size();
  const double n = static_cast<double>(reference.size());
  std::vector<double> sq(d, 0.0);
  for (const auto& row : reference)
    for (size_t k = 0; k < d; ++k) sq[k] += (row[k] - s.mean[k]) * (row[k] - s.mean[k]);
  for (size_t k = 0; k < d; ++k) {
    const double sd = std::sqrt(sq[k] / (n - 1));
    s.sd.push_back(sd > 1e-8 ? sd : 1.0);
  }
  return s;
}

std::vector<std::vector<float>> standardise(const std::vector<std::vector<float>>& x, const FeatureScale& scale) {
  std::vector<std::vector<float>> out(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    if (x[i].size() != scale.mean.size())
      throw Error(ErrorCode::kInvalidArgument, "fid",
                  "descriptors of dimension " + std::to_string(x[i].size()) + " for a scale of " +
                      std::to_string(scale.mean.size()));
    out[i].resize(x[i].size());
    for (size_t k = 0; k < x[i].size(); ++k) out[i][k] = static_cast<float>((x[i][k] - scale.mean[k]) / scale.sd[k]);
  }
  return out;
}

}  // namespace effort
