#include "model/spectral.h"

#include "util/error.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>
#include <random>

namespace plcr {

bool SpectralOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (num_clusters < 2) return fail("branch factor K must be >= 2, got " + std::to_string(num_clusters));
  if (kmeans_restarts < 1) return fail("kmeans_restarts must be >= 1");
  if (kmeans_iterations < 1) return fail("kmeans_iterations must be >= 1");
  if (!(subspace_tau > 0 && subspace_tau <= 1)) return fail("subspace_tau must be in (0, 1]");
  return true;
}

double SubspaceCountTerm(double s, double tau) {
  if (s >= tau) return 1.0;
  return std::log2(1.0 + s * s / (tau * tau));
}

Eigen::MatrixXd PackedOuterProducts(const Eigen::MatrixXd& u) {
  const Eigen::Index n = u.rows(), k = u.cols();
  const Eigen::Index p = k * (k + 1) / 2;
  Eigen::MatrixXd f(n, p);
  const double root2 = std::sqrt(2.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index c = 0;
    for (Eigen::Index a = 0; a < k; ++a) f(i, c++) = u(i, a) * u(i, a);
    for (Eigen::Index a = 0; a < k; ++a)
      for (Eigen::Index b = a + 1; b < k; ++b) f(i, c++) = root2 * u(i, a) * u(i, b);
  }
  return f;
}

std::vector<int> KMeans(const Eigen::MatrixXd& points, int k, int restarts, int iterations, uint64_t seed,
                        double* inertia_out) {
  const Eigen::Index n = points.rows();
  PLCR_CHECK(n >= k && k >= 1);
  std::mt19937_64 rng(seed);
  std::vector<int> best;
  double best_inertia = std::numeric_limits<double>::infinity();
  std::vector<int> labels(n);
  Eigen::VectorXd nearest(n);
  for (int restart = 0; restart < restarts; ++restart) {
    // k-means++ seeding.
    Eigen::MatrixXd centres(k, points.cols());
    std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
    centres.row(0) = points.row(pick(rng));
    for (Eigen::Index i = 0; i < n; ++i) nearest[i] = (points.row(i) - centres.row(0)).squaredNorm();
    for (int c = 1; c < k; ++c) {
      const double total = nearest.sum();
      Eigen::Index chosen = pick(rng);
      if (total > 0) {
        double target = std::uniform_real_distribution<double>(0.0, total)(rng);
        for (Eigen::Index i = 0; i < n; ++i) {
          target -= nearest[i];
          if (target <= 0) {
            chosen = i;
            break;
          }
        }
      }
      centres.row(c) = points.row(chosen);
      for (Eigen::Index i = 0; i < n; ++i)
        nearest[i] = std::min(nearest[i], (points.row(i) - centres.row(c)).squaredNorm());
    }
    double inertia = 0;
    for (int it = 0; it < iterations; ++it) {
      bool changed = it == 0;
      inertia = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        int arg = 0;
        double dist = std::numeric_limits<double>::infinity();
        for (int c = 0; c < k; ++c) {
          const double d = (points.row(i) - centres.row(c)).squaredNorm();
          if (d < dist) {
            dist = d;
            arg = c;
          }
        }
        if (labels[i] != arg) changed = true;
        labels[i] = arg;
        inertia += dist;
      }
      if (!changed) break;
      Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, points.cols());
      Eigen::VectorXd counts = Eigen::VectorXd::Zero(k);
      for (Eigen::Index i = 0; i < n; ++i) {
        sums.row(labels[i]) += points.row(i);
        counts[labels[i]] += 1;
      }
      for (int c = 0; c < k; ++c)
        if (counts[c] > 0)
          centres.row(c) = sums.row(c) / counts[c];
        else
          centres.row(c) = points.row(pick(rng));  // re-seed an empty cluster
    }
    if (inertia < best_inertia) {
      best_inertia = inertia;
      best = labels;
    }
  }
  if (inertia_out) *inertia_out = best_inertia;
  return best;
}

SpectralResult SpectralCluster(const Eigen::MatrixXd& affinity_factor, const SpectralOptions& options) {
  std::string why;
  PLCR_CHECK_MSG(options.Check(&why), why);
  const Eigen::Index n = affinity_factor.rows();
  const int clusters = options.num_clusters;
  PLCR_CHECK(n >= clusters);
  Eigen::MatrixXd g = PackedOuterProducts(affinity_factor);  // F, then G in place
  // Degrees d = W 1 = F (F^T 1); every d_i >= w_ii = 1.
  const Eigen::VectorXd column_sums = g.colwise().sum().transpose();
  const Eigen::VectorXd degree = g * column_sums;
  g = degree.cwiseSqrt().cwiseInverse().asDiagonal() * g;
  const Eigen::Index p = g.cols();
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(p, p);
  gram.selfadjointView<Eigen::Lower>().rankUpdate(g.transpose());
  gram = gram.selfadjointView<Eigen::Lower>();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram);
  // Eigenvalues of N = G G^T, descending; the Laplacian's are 1 - these.
  const Eigen::VectorXd& ascending = eig.eigenvalues();
  SpectralResult result;
  result.laplacian_eigenvalues.resize(p);
  double estimate = 0.0;
  for (Eigen::Index i = 0; i < p; ++i) {
    const double sigma = std::max(0.0, 1.0 - ascending[p - 1 - i]);
    result.laplacian_eigenvalues[i] = sigma;
    estimate += 1.0 - SubspaceCountTerm(sigma, options.subspace_tau);
  }
  result.estimated_subspaces = estimate;
  result.estimated_subspaces_rounded = static_cast<int>(std::lround(estimate));

  // Embedding: top K eigenvectors of N, y_c = G v_c / sqrt(lambda_c), rows normalized.
  const int top = static_cast<int>(std::min<Eigen::Index>(clusters, p));
  Eigen::MatrixXd embedding(n, top);
  for (int c = 0; c < top; ++c) {
    const double lambda = std::max(ascending[p - 1 - c], 1e-300);
    embedding.col(c) = g * eig.eigenvectors().col(p - 1 - c) / std::sqrt(lambda);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const double norm = embedding.row(i).norm();
    if (norm > 0) embedding.row(i) /= norm;
  }
  result.labels = KMeans(embedding, clusters, options.kmeans_restarts, options.kmeans_iterations, options.seed);
  return result;
}

}  // namespace plcr
