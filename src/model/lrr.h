// Low-rank representation (Liu et al., ICML 2010 / TPAMI 2013):
//   min ||Z||_* + lambda ||E||_{2,1}  s.t.  X = X Z + E,
// solved in the row space of X (Z = Q Z~, Q an orthonormal basis of span(X^T),
// rank r <= d), so every iteration costs O(n r d) and no n x n matrix exists.
#pragma once

#include <Eigen/Core>

#include <string>

namespace plcr {

struct LrrOptions {
  // Weight of the column-sparse error term (data scaled to unit mean column norm).
  double lambda = 0.5;
  // Inexact ALM: penalty mu starts at mu_initial, grows by rho each iteration.
  double mu_initial = 1e-2;
  double mu_max = 1e8;
  double rho = 1.5;
  // Stop when both constraint residuals (max abs) fall below this.
  double tolerance = 1e-6;
  int max_iterations = 500;
  // Singular values of X below rank_tolerance * largest are dropped (rank r).
  double rank_tolerance = 1e-9;

  bool Check(std::string* error) const;
};

struct LrrResult {
  // Skinny SVD of the representation: Z = left * diag(singular_values) * right^T,
  // left is n x k with orthonormal columns (k <= r). right is not kept.
  Eigen::MatrixXd left;
  Eigen::VectorXd singular_values;  // descending
  int rank_of_data = 0;             // r
  int iterations = 0;
  bool converged = false;
  double residual = 0.0;            // final max constraint violation
  double error_column_share = 0.0;  // share of columns with a nonzero E column
};

// X is d x n (one sample per column).
LrrResult SolveLrr(const Eigen::MatrixXd& samples, const LrrOptions& options);

// The affinity factor U~ of the paper: rows of U Sigma^(1/2) normalized to unit
// length, keeping at most max_rank leading singular directions (and only those
// above relative_tolerance * largest). Then w_ij = (u~_i . u~_j)^2.
Eigen::MatrixXd AffinityFactor(const LrrResult& lrr, int max_rank, double relative_tolerance = 1e-6);

}  // namespace plcr
