#include "reconstruct/camera.h"
#include "reconstruct/constrained_lsq.h"
#include "skeleton/synthetic.h"

#include <numbers>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace plcr {
namespace {

WeakPerspectiveCamera RandomCamera(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  WeakPerspectiveCamera c;
  c.rotation = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  c.scale = 1.5 + u(rng);
  c.translation = Eigen::Vector2d(640 + 100 * u(rng), 360 + 100 * u(rng));
  return c;
}

TEST(Camera, FitRecoversAKnownCamera) {
  std::mt19937_64 rng(2);
  SyntheticPoseAngles a;
  a.r_elbow_flex = 1.2;
  a.l_hip_flex = 0.5;
  const JointPositions pose = SyntheticPose(a);
  for (int trial = 0; trial < 20; ++trial) {
    const WeakPerspectiveCamera truth = RandomCamera(rng);
    Observation o;
    o.keypoints_in_image = truth.Project(pose);
    WeakPerspectiveCamera fitted;
    ASSERT_TRUE(FitCamera(pose, o, &fitted));
    EXPECT_NEAR(fitted.scale, truth.scale, 1e-9);
    EXPECT_LT((fitted.Projection() - truth.Projection()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((fitted.translation - truth.translation).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_NEAR(fitted.rotation.determinant(), 1.0, 1e-12);
    EXPECT_LT(ReprojectionError(fitted, pose, o), 1e-12);
    // Fixed scale at the true value gives the same camera.
    WeakPerspectiveCamera fixed;
    ASSERT_TRUE(FitCameraFixedScale(pose, o, truth.scale, &fixed));
    EXPECT_LT((fixed.Projection() - truth.Projection()).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Camera, WeightsIgnoreMissingJoints) {
  std::mt19937_64 rng(3);
  const JointPositions pose = SyntheticPose(SyntheticPoseAngles{});
  const WeakPerspectiveCamera truth = RandomCamera(rng);
  Observation o;
  o.keypoints_in_image = truth.Project(pose);
  o.weights[kRWrist] = 0;
  o.keypoints_in_image.col(kRWrist) << 1e6, -1e6;  // garbage where the weight is 0
  WeakPerspectiveCamera fitted;
  ASSERT_TRUE(FitCamera(pose, o, &fitted));
  EXPECT_LT((fitted.Projection() - truth.Projection()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Camera, DegenerateInputsAreRefused) {
  JointPositions pose = JointPositions::Zero();
  Observation o;
  WeakPerspectiveCamera c;
  EXPECT_FALSE(FitCamera(pose, o, &c));                                             // all points identical
  for (int l = 0; l < kNumJoints; ++l) pose.col(l) = Eigen::Vector3d(l, 2 * l, 0);  // collinear
  EXPECT_FALSE(FitCamera(pose, o, &c));
  o.weights.setZero();
  o.weights[0] = o.weights[1] = 1;
  EXPECT_FALSE(FitCamera(SyntheticPose(SyntheticPoseAngles{}), o, &c));  // two joints
}

TEST(Camera, PlanarCandidatesContainTheTruth) {
  std::mt19937_64 rng(4);
  JointPositions pose = SyntheticPose(SyntheticPoseAngles{});
  for (int j : TorsoJoints()) pose(2, j) = 0.3 * pose(0, j) - 0.1 * pose(1, j);  // torso exactly planar
  for (int trial = 0; trial < 20; ++trial) {
    const WeakPerspectiveCamera truth = RandomCamera(rng);
    Observation o;
    o.keypoints_in_image = truth.Project(pose);
    std::array<WeakPerspectiveCamera, 2> candidates;
    ASSERT_EQ(PlanarCameraCandidates(pose, o, TorsoJoints(), &candidates), 2);
    double best = 1e9;
    for (const auto& c : candidates) best = std::min(best, (c.Projection() - truth.Projection()).cwiseAbs().maxCoeff());
    EXPECT_LT(best, 1e-8) << trial;
    // Both candidates reproduce the planar points exactly: that is the ambiguity.
    Observation torso = o;
    torso.weights.setZero();
    for (int j : TorsoJoints()) torso.weights[j] = 1;
    for (const auto& c : candidates) EXPECT_LT(ReprojectionError(c, pose, torso), 1e-12);
  }
}

// Brute force over the circle / sphere, to check the secular-equation solver.
TEST(ConstrainedLsq, SphereMatchesBruteForce) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0, 1);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(6, 2, [&] { return normal(rng); });
    const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(6, [&] { return 3 * normal(rng); });
    const double radius = 0.2 + std::abs(normal(rng));
    const ConstrainedLsqResult r = LeastSquaresOnSphere(a, b, radius);
    EXPECT_NEAR(r.x.norm(), radius, 1e-10);
    double best = 1e300;
    Eigen::Vector2d best_x = Eigen::Vector2d::Zero();
    for (int k = 0; k < 200000; ++k) {
      const double t = 2 * std::numbers::pi * k / 200000.0;
      const Eigen::Vector2d x(radius * std::cos(t), radius * std::sin(t));
      const double f = (a * x - b).squaredNorm();
      if (f < best) {
        best = f;
        best_x = x;
      }
    }
    const double solved = (a * r.x - b).squaredNorm();
    EXPECT_LE(solved, best + 1e-9) << trial;
    EXPECT_LT((r.x - best_x).norm(), 1e-3 * radius) << trial;
  }
}

TEST(ConstrainedLsq, HardCase) {
  // A^T b orthogonal to the smallest eigenvector, radius large: the hard case.
  Eigen::MatrixXd a(2, 2);
  a << 1, 0, 0, 2;
  Eigen::VectorXd b(2);
  b << 0, 1;  // c = (0, 2), lambda = (1, 4)
  const ConstrainedLsqResult r = LeastSquaresOnSphere(a, b, 3.0);
  EXPECT_NEAR(r.x.norm(), 3.0, 1e-10);
  // Minimum at mu = -1: x_2 = 2 / (4 - 1), x_1 = +-sqrt(9 - 4/9).
  EXPECT_TRUE(r.hard_case);
  EXPECT_NEAR(std::abs(r.x[1]), 2.0 / 3.0, 1e-9);
  EXPECT_NEAR(std::abs(r.x[0]), std::sqrt(9 - 4.0 / 9.0), 1e-9);
}

TEST(ConstrainedLsq, EllipsoidMeetsTheConstraintAndBeatsSampling) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> normal(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(8, 3, [&] { return normal(rng); });
    const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(8, [&] { return normal(rng); });
    const Eigen::MatrixXd g = Eigen::MatrixXd::NullaryExpr(3, 3, [&] { return normal(rng); });
    const Eigen::MatrixXd c = g * g.transpose() + Eigen::MatrixXd::Identity(3, 3);
    const Eigen::VectorXd d = Eigen::VectorXd::NullaryExpr(3, [&] { return 0.3 * normal(rng); });
    const double e = 0.5, target = 4.0;
    Eigen::VectorXd x;
    ASSERT_TRUE(LeastSquaresOnEllipsoid(a, b, c, d, e, target, &x));
    EXPECT_NEAR(x.dot(c * x) + 2 * d.dot(x) + e, target, 1e-9);
    const double solved = (a * x - b).squaredNorm();
    // Random points on the ellipsoid (scaled along rays from its centre) never do better.
    const Eigen::VectorXd centre = -c.ldlt().solve(d);
    const double level = target - e + d.dot(c.ldlt().solve(d));
    double sampled = 1e300;
    for (int k = 0; k < 20000; ++k) {
      Eigen::Vector3d dir(normal(rng), normal(rng), normal(rng));
      const double t = std::sqrt(level / dir.dot(c * dir));
      const Eigen::VectorXd y = centre + t * dir;
      sampled = std::min(sampled, (a * y - b).squaredNorm());
    }
    EXPECT_GE(sampled, solved - 1e-9) << trial;
  }
}

}  // namespace
}  // namespace plcr
