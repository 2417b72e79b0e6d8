#include "model/lrr.h"

#include "util/error.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace plcr {
namespace {

// Singular value thresholding of an r x n matrix with r << n, through the
// eigen-decomposition of the r x r Gram matrix.
Eigen::MatrixXd ShrinkSingularValues(const Eigen::MatrixXd& m, double threshold) {
  const Eigen::MatrixXd gram = m * m.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram);
  const Eigen::VectorXd& s2 = eig.eigenvalues();
  Eigen::VectorXd factor(s2.size());
  for (int i = 0; i < s2.size(); ++i) {
    const double s = std::sqrt(std::max(s2[i], 0.0));
    factor[i] = s > threshold ? (s - threshold) / s : 0.0;
  }
  const Eigen::MatrixXd& u = eig.eigenvectors();
  // U diag(f) U^T m
  return u * (factor.asDiagonal() * (u.transpose() * m));
}

}  // namespace

bool LrrOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(lambda > 0)) return fail("lrr lambda must be > 0, got " + std::to_string(lambda));
  if (!(mu_initial > 0) || !(mu_max >= mu_initial)) return fail("lrr mu_initial must be > 0 and <= mu_max");
  if (!(rho > 1)) return fail("lrr rho must be > 1, got " + std::to_string(rho));
  if (!(tolerance > 0)) return fail("lrr tolerance must be > 0");
  if (max_iterations < 1) return fail("lrr max_iterations must be >= 1");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return fail("lrr rank_tolerance must be in (0, 1)");
  return true;
}

LrrResult SolveLrr(const Eigen::MatrixXd& samples, const LrrOptions& options) {
  std::string why;
  PLCR_CHECK_MSG(options.Check(&why), why);
  const Eigen::Index n = samples.cols();
  PLCR_CHECK(n >= 2);

  // Scale to unit mean column norm so lambda means the same at every node.
  const double mean_norm = samples.colwise().norm().mean();
  PLCR_CHECK(mean_norm > 0);
  const Eigen::MatrixXd x = samples / mean_norm;

  // Skinny SVD of X from its d x d Gram: X = U S V^T, Q = V = X^T U S^-1.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> xeig(x * x.transpose());
  const Eigen::VectorXd& xs2 = xeig.eigenvalues();  // ascending
  const double largest = std::sqrt(std::max(xs2[xs2.size() - 1], 0.0));
  std::vector<int> keep;
  for (int i = static_cast<int>(xs2.size()) - 1; i >= 0; --i) {
    const double s = std::sqrt(std::max(xs2[i], 0.0));
    if (s > options.rank_tolerance * largest) keep.push_back(i);
  }
  const int r = static_cast<int>(keep.size());
  Eigen::MatrixXd ux(x.rows(), r);
  Eigen::VectorXd sx(r);
  for (int k = 0; k < r; ++k) {
    ux.col(k) = xeig.eigenvectors().col(keep[k]);
    sx[k] = std::sqrt(xs2[keep[k]]);
  }
  // Dictionary in the reduced space: A = X Q = U S (d x r); A^T A = S^2.
  const Eigen::MatrixXd a = ux * sx.asDiagonal();
  const Eigen::MatrixXd at = a.transpose();
  const Eigen::VectorXd inverse_diag = (Eigen::VectorXd::Ones(r) + sx.cwiseAbs2()).cwiseInverse();

  Eigen::MatrixXd z = Eigen::MatrixXd::Zero(r, n);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(r, n);
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(x.rows(), n);
  Eigen::MatrixXd y1 = Eigen::MatrixXd::Zero(x.rows(), n);
  Eigen::MatrixXd y2 = Eigen::MatrixXd::Zero(r, n);
  Eigen::MatrixXd az(x.rows(), n);
  double mu = options.mu_initial;

  LrrResult result;
  result.rank_of_data = r;
  for (int it = 1; it <= options.max_iterations; ++it) {
    result.iterations = it;
    j = ShrinkSingularValues(z + y2 / mu, 1.0 / mu);
    z.noalias() = at * (x - e + y1 / mu);
    z += j - y2 / mu;
    z = inverse_diag.asDiagonal() * z;
    az.noalias() = a * z;
    // Column shrinkage for the l2,1 term.
    e = x - az + y1 / mu;
    const double threshold = options.lambda / mu;
    for (Eigen::Index c = 0; c < n; ++c) {
      const double norm = e.col(c).norm();
      if (norm > threshold)
        e.col(c) *= (norm - threshold) / norm;
      else
        e.col(c).setZero();
    }
    const Eigen::MatrixXd leq1 = x - az - e;
    const Eigen::MatrixXd leq2 = z - j;
    const double residual = std::max(leq1.cwiseAbs().maxCoeff(), leq2.cwiseAbs().maxCoeff());
    result.residual = residual;
    if (residual < options.tolerance) {
      result.converged = true;
      break;
    }
    y1 += mu * leq1;
    y2 += mu * leq2;
    mu = std::min(options.rho * mu, options.mu_max);
  }
  int nonzero_e = 0;
  for (Eigen::Index c = 0; c < n; ++c) nonzero_e += e.col(c).squaredNorm() > 0 ? 1 : 0;
  result.error_column_share = static_cast<double>(nonzero_e) / static_cast<double>(n);

  // Skinny SVD of Z = Q Z~: Z~ = U' S' V'^T from its r x r Gram; left = Q U'.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> zeig(z * z.transpose());
  const Eigen::MatrixXd q = x.transpose() * ux * sx.cwiseInverse().asDiagonal();  // n x r
  result.singular_values.resize(r);
  Eigen::MatrixXd u_reduced(r, r);
  for (int k = 0; k < r; ++k) {
    const int src = r - 1 - k;  // descending
    result.singular_values[k] = std::sqrt(std::max(zeig.eigenvalues()[src], 0.0));
    u_reduced.col(k) = zeig.eigenvectors().col(src);
  }
  result.left = q * u_reduced;
  return result;
}

Eigen::MatrixXd AffinityFactor(const LrrResult& lrr, int max_rank, double relative_tolerance) {
  PLCR_CHECK(max_rank >= 1);
  const Eigen::VectorXd& s = lrr.singular_values;
  int k = 0;
  while (k < s.size() && k < max_rank && s[k] > relative_tolerance * s[0]) ++k;
  k = std::max(k, 1);
  Eigen::MatrixXd u = lrr.left.leftCols(k) * s.head(k).cwiseSqrt().asDiagonal();
  for (Eigen::Index i = 0; i < u.rows(); ++i) {
    const double norm = u.row(i).norm();
    if (norm > 0) u.row(i) /= norm;
  }
  return u;
}

}  // namespace plcr
