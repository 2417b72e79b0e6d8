// Spectral clustering: the packed affinity, k-means, the subspace-count term.
#include "model/spectral.h"
#include "../common/clustering.h"

#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace plcr {
namespace {

using test::ClusteringAccuracy;

TEST(Spectral, PackedOuterProductsGiveSquaredDotProducts) {
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(6, 4);
  const Eigen::MatrixXd f = PackedOuterProducts(u);
  EXPECT_EQ(f.cols(), 10);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(f.row(i).dot(f.row(j)), std::pow(u.row(i).dot(u.row(j)), 2), 1e-12);
}

TEST(Spectral, KMeansSeparatesBlobsDeterministically) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal(0.0, 0.1);
  Eigen::MatrixXd points(90, 2);
  for (int i = 0; i < 90; ++i) points.row(i) << (i / 30) * 3.0 + normal(rng), normal(rng);
  const std::vector<int> a = KMeans(points, 3, 4, 50, 9), b = KMeans(points, 3, 4, 50, 9);
  EXPECT_EQ(a, b);
  std::vector<int> truth(90);
  for (int i = 0; i < 90; ++i) truth[i] = i / 30;
  EXPECT_EQ(ClusteringAccuracy(a, truth, 3), 1.0);
}

TEST(Spectral, SubspaceCountTerm) {
  EXPECT_DOUBLE_EQ(SubspaceCountTerm(0.0, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(SubspaceCountTerm(0.1, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(SubspaceCountTerm(0.5, 0.1), 1.0);
  EXPECT_NEAR(SubspaceCountTerm(0.05, 0.1), std::log2(1.25), 1e-15);
}

}  // namespace
}  // namespace plcr
