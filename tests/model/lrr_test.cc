#include "model/lrr.h"
#include "model/spectral.h"
#include "../common/clustering.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

namespace plcr {
namespace {

using test::ClusteringAccuracy;

// n_per points from each of `count` random subspaces of dimension dim in R^54.
Eigen::MatrixXd UnionOfSubspaces(int count, int dim, int n_per, double noise, std::vector<int>* truth, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd x(54, count * n_per);
  truth->clear();
  for (int s = 0; s < count; ++s) {
    Eigen::MatrixXd basis = Eigen::MatrixXd::NullaryExpr(54, dim, [&] { return normal(rng); });
    basis = Eigen::HouseholderQR<Eigen::MatrixXd>(basis).householderQ() * Eigen::MatrixXd::Identity(54, dim);
    for (int i = 0; i < n_per; ++i) {
      const Eigen::VectorXd c = Eigen::VectorXd::NullaryExpr(dim, [&] { return normal(rng); });
      const Eigen::VectorXd e = Eigen::VectorXd::NullaryExpr(54, [&] { return normal(rng); });
      x.col(s * n_per + i) = basis * c + noise * std::sqrt(static_cast<double>(dim) / 54.0) * e;
      truth->push_back(s);
    }
  }
  return x;
}

TEST(Lrr, ClustersUnionOfSubspacesWithNoise) {
  std::vector<int> truth;
  const Eigen::MatrixXd x = UnionOfSubspaces(3, 4, 120, 0.05, &truth, 11);
  const LrrResult lrr = SolveLrr(x, LrrOptions{});
  EXPECT_TRUE(lrr.converged);
  SpectralOptions options;
  options.num_clusters = 3;
  const SpectralResult result = SpectralCluster(AffinityFactor(lrr, 54), options);
  EXPECT_GE(ClusteringAccuracy(result.labels, truth, 3), 0.95);
  // The estimate of the number of subspaces sees the three.
  EXPECT_EQ(result.estimated_subspaces_rounded, 3);
}

TEST(Lrr, OneSubspaceIsEstimatedAsOne) {
  std::vector<int> truth;
  const Eigen::MatrixXd x = UnionOfSubspaces(1, 6, 200, 0.01, &truth, 5);
  const LrrResult lrr = SolveLrr(x, LrrOptions{});
  SpectralOptions options;
  const SpectralResult result = SpectralCluster(AffinityFactor(lrr, 54), options);
  EXPECT_EQ(result.estimated_subspaces_rounded, 1);
}

// Liu et al.'s inexact ALM on the full n x n problem, for comparison.
Eigen::MatrixXd DenseLrr(const Eigen::MatrixXd& samples, const LrrOptions& o, int iterations) {
  const Eigen::MatrixXd x = samples / samples.colwise().norm().mean();
  const Eigen::Index n = x.cols();
  Eigen::MatrixXd z = Eigen::MatrixXd::Zero(n, n), j = z, y2 = z;
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(x.rows(), n), y1 = e;
  const Eigen::MatrixXd inv = (Eigen::MatrixXd::Identity(n, n) + x.transpose() * x).inverse();
  double mu = o.mu_initial;
  for (int it = 0; it < iterations; ++it) {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(z + y2 / mu, Eigen::ComputeThinU | Eigen::ComputeThinV);
    Eigen::VectorXd s = (svd.singularValues().array() - 1.0 / mu).max(0.0);
    j = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
    z = inv * (x.transpose() * (x - e) + j + (x.transpose() * y1 - y2) / mu);
    e = x - x * z + y1 / mu;
    for (Eigen::Index c = 0; c < n; ++c) {
      const double norm = e.col(c).norm(), t = o.lambda / mu;
      e.col(c) = norm > t ? Eigen::VectorXd(e.col(c) * ((norm - t) / norm)) : Eigen::VectorXd::Zero(x.rows());
    }
    const Eigen::MatrixXd leq1 = x - x * z - e, leq2 = z - j;
    if (std::max(leq1.cwiseAbs().maxCoeff(), leq2.cwiseAbs().maxCoeff()) < o.tolerance) break;
    y1 += mu * leq1;
    y2 += mu * leq2;
    mu = std::min(o.rho * mu, o.mu_max);
  }
  return z;
}

TEST(Lrr, ReducedSolutionAndFactorizedAffinityEqualTheDenseOnes) {
  std::vector<int> truth;
  // More samples (70) than dimensions (54), so the row-space reduction matters.
  const Eigen::MatrixXd x = UnionOfSubspaces(2, 3, 35, 0.02, &truth, 3);
  LrrOptions options;
  const LrrResult lrr = SolveLrr(x, options);
  ASSERT_TRUE(lrr.converged);
  const Eigen::MatrixXd z_dense = DenseLrr(x, options, options.max_iterations);
  // Same singular values.
  Eigen::BDCSVD<Eigen::MatrixXd> svd(z_dense, Eigen::ComputeThinU);
  const int k = static_cast<int>(lrr.singular_values.size());
  for (int i = 0; i < k; ++i) EXPECT_NEAR(lrr.singular_values[i], svd.singularValues()[i], 1e-6) << i;
  // Dense affinity from the dense Z, exactly as the paper defines it.
  int rank = 0;
  while (rank < svd.singularValues().size() && svd.singularValues()[rank] > 1e-6 * svd.singularValues()[0]) ++rank;
  Eigen::MatrixXd u = svd.matrixU().leftCols(rank) * svd.singularValues().head(rank).cwiseSqrt().asDiagonal();
  u.rowwise().normalize();
  const Eigen::MatrixXd w_dense = (u * u.transpose()).cwiseAbs2();
  // Factorized: F F^T from the reduced solution.
  const Eigen::MatrixXd factor = AffinityFactor(lrr, 54);
  const Eigen::MatrixXd f = PackedOuterProducts(factor);
  const Eigen::MatrixXd w_factored = f * f.transpose();
  EXPECT_LT((w_dense - w_factored).cwiseAbs().maxCoeff(), 1e-5);
  // And the spectrum the clustering uses matches the dense normalized Laplacian.
  const Eigen::VectorXd d = w_dense.rowwise().sum();
  const Eigen::MatrixXd normalized =
      d.cwiseSqrt().cwiseInverse().asDiagonal() * w_dense * d.cwiseSqrt().cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Eigen::MatrixXd::Identity(x.cols(), x.cols()) - normalized);
  SpectralOptions spectral;
  const SpectralResult result = SpectralCluster(factor, spectral);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(result.laplacian_eigenvalues[i], eig.eigenvalues()[i], 1e-6) << i;
  EXPECT_EQ(ClusteringAccuracy(result.labels, truth, 2), 1.0);
}

TEST(Lrr, OptionsCheckNamesTheField) {
  LrrOptions o;
  std::string why;
  EXPECT_TRUE(o.Check(&why));
  o.rho = 1.0;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("rho"), std::string::npos);
}

}  // namespace
}  // namespace plcr
