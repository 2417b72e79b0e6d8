// Normalized spectral clustering (Ng-Jordan-Weiss) of the LRR affinity
// w_ij = (u~_i . u~_j)^2 without any n x n matrix: W = F F^T with
// F_i = vec(u~_i u~_i^T) packed to k(k+1)/2 numbers, so the normalized
// affinity D^-1/2 W D^-1/2 = G G^T has its nonzero spectrum in the small
// p x p matrix G^T G. Memory O(n k^2).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace plcr {

struct SpectralOptions {
  int num_clusters = 2;     // K
  int kmeans_restarts = 8;  // k-means++ restarts; the lowest inertia wins
  int kmeans_iterations = 100;
  uint64_t seed = 1;
  // tau of the subspace-count estimate (LRR, TPAMI 2013, Sec. 5.4) on the
  // eigenvalues of the normalized Laplacian.
  double subspace_tau = 0.1;

  bool Check(std::string* error) const;
};

struct SpectralResult {
  std::vector<int> labels;                // per sample, 0..K-1
  Eigen::VectorXd laplacian_eigenvalues;  // the smallest ones, ascending (others are 1)
  double estimated_subspaces = 0.0;       // n - sum_i f_tau(sigma_i), before rounding
  int estimated_subspaces_rounded = 0;
};

// F_i = vec(u u^T) packed (diagonal, then sqrt(2) * upper off-diagonal), so
// F_i . F_j = (u_i . u_j)^2.
Eigen::MatrixXd PackedOuterProducts(const Eigen::MatrixXd& affinity_factor);

// affinity_factor: n x k, the U~ of AffinityFactor().
SpectralResult SpectralCluster(const Eigen::MatrixXd& affinity_factor, const SpectralOptions& options);

// f_tau of the estimate: 1 for s >= tau, else log2(1 + s^2 / tau^2).
double SubspaceCountTerm(double s, double tau);

// k-means on the rows of points; deterministic for a seed.
std::vector<int> KMeans(const Eigen::MatrixXd& points, int k, int restarts, int iterations, uint64_t seed,
                        double* inertia = nullptr);

}  // namespace plcr
