#pragma once
// The Frechet distance between two Gaussians fitted to embeddings: FID as the text-to-motion
// literature computes it on a motion evaluator's embeddings (Guo et al. 2022, after Heusel et al.
// 2017): |mu1 - mu2|^2 + tr(S1) + tr(S2) - 2 tr((S1 S2)^(1/2)). In double, torch-free.
#include <cstddef>
#include <vector>

namespace effort {

/// A dense row-major matrix of doubles.
struct Matrix {
  int rows = 0, cols = 0;
  std::vector<double> v;
  Matrix() = default;
  Matrix(int r, int c) : rows(r), cols(c), v(static_cast<std::size_t>(r) * c, 0.0) {}
  double& at(int r, int c) { return v[static_cast<std::size_t>(r) * cols + c]; }
  double at(int r, int c) const { return v[static_cast<std::size_t>(r) * cols + c]; }
};

/// Mean and covariance of a set of row vectors (covariance with n - 1, as numpy.cov).
struct Gaussian {
  std::vector<double> mean;
  Matrix cov;
};

/// Fits a Gaussian to the rows of `x` (at least 2 rows); an Error names a ragged or empty input.
Gaussian fit_gaussian(const std::vector<std::vector<float>>& x);

/// Eigenvalues (ascending) and eigenvectors (columns of `vectors`) of a symmetric matrix, by
/// cyclic Jacobi rotations to machine precision.
void symmetric_eigen(const Matrix& a, std::vector<double>& values, Matrix& vectors);

/// tr((A B)^(1/2)) for symmetric positive semi-definite A and B: the eigenvalues of
/// A^(1/2) B A^(1/2) are those of A B, and it is symmetric, so no complex square root is needed.
/// Eigenvalues below zero (rounding) count as zero.
double trace_sqrt_product(const Matrix& a, const Matrix& b);

/// The Frechet distance of two Gaussians of the same dimension.
double frechet_distance(const Gaussian& a, const Gaussian& b);

/// Per-dimension mean and standard deviation of a reference set of descriptors. Hand-made
/// descriptors (kinetic energies, shares of frames) have unlike units, so FID_k and FID_g are
/// taken after standardising both sets by the real set's scale, as Bailando does; a dimension
/// constant over the reference keeps unit scale.
struct FeatureScale {
  std::vector<double> mean, sd;
};
FeatureScale feature_scale(const std::vector<std::vector<float>>& reference);
std::vector<std::vector<float>> standardise(const std::vector<std::vector<float>>& x, const FeatureScale& scale);

}  // namespace effort
