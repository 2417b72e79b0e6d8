#include "reconstruct/reconstruct.h"
#include "../common/synthetic_model.h"
#include "../common/test_camera.h"
#include "skeleton/synthetic.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>
#include <thread>

namespace plcr {
namespace {

using test::SyntheticModel;

WeakPerspectiveCamera TestCamera(double azimuth) {
  return test::UprightCamera(0.15, azimuth, 1.7, Eigen::Vector2d(320, 240));
}

// A pose in the span of node `node`'s block: mean + B_i w.
JointPositions PoseInBlock(const ReconstructionModel& model, int node, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  const NodeBlock& block = model.model().blocks[node];
  PoseVector pose = model.model().global_mean;
  for (Eigen::Index c = 0; c < block.bases.cols(); ++c)
    pose += 0.5 * std::sqrt(block.variances[c]) * normal(rng) * block.bases.col(c);
  return ToJointPositions(pose);
}

TEST(Reconstruct, ExactRecoveryInTheSpanOfABlockWithAKnownCamera) {
  const ReconstructionModel& model = SyntheticModel();
  for (int node : {1, 2, model.model().NumNodes() - 1}) {
    const JointPositions truth = PoseInBlock(model, node, 100 + node);
    const WeakPerspectiveCamera camera = TestCamera(0.7);
    Observation o;
    o.keypoints_in_image = camera.Project(truth);
    ReconstructOptions options;
    options.locality_max_distance = 0;  // the anchor's block only
    options.max_bases = static_cast<int>(model.model().blocks[node].bases.cols());
    options.tolerance = 0;
    options.inner_iterations = 100;
    options.inner_tolerance = 1e-14;
    options.refine_camera = false;  // the camera is known
    WarmStart warm{node, camera};
    ReconstructResult result;
    ASSERT_TRUE(Reconstruct(options, model, o, &result, &warm)) << TerminationName(result.termination);
    EXPECT_EQ(result.anchor_node, node);
    const double error = (result.joints_in_model - truth).colwise().norm().maxCoeff();
    EXPECT_LT(error, 1e-6) << "node " << node;
    EXPECT_LT(result.reprojection_rmse, 1e-6);
    for (int n : result.selected_nodes) EXPECT_EQ(n, node);
  }
}

TEST(Reconstruct, AMissingJointChangesNothingWhenConsistent) {
  const ReconstructionModel& model = SyntheticModel();
  const int node = 1;
  const JointPositions truth = PoseInBlock(model, node, 7);
  const WeakPerspectiveCamera camera = TestCamera(-1.1);
  Observation full;
  full.keypoints_in_image = camera.Project(truth);
  Observation missing = full;
  missing.weights[kLWrist] = 0;
  missing.keypoints_in_image.col(kLWrist) << -5000, 12345;  // ignored
  ReconstructOptions options;
  options.locality_max_distance = 0;
  options.max_bases = static_cast<int>(model.model().blocks[node].bases.cols());
  options.tolerance = 0;
  options.inner_iterations = 100;
  options.inner_tolerance = 1e-14;
  options.refine_camera = false;
  WarmStart warm{node, camera};
  ReconstructResult a, b;
  ASSERT_TRUE(Reconstruct(options, model, full, &a, &warm));
  ASSERT_TRUE(Reconstruct(options, model, missing, &b, &warm));
  EXPECT_LT((a.joints_in_model - b.joints_in_model).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((b.joints_in_model - truth).colwise().norm().maxCoeff(), 1e-6);
}

TEST(Reconstruct, BasisPenaltyKeepsFewerBasesOnlyWhenTheFitCannotExplainThe2D) {
  const ReconstructionModel& model = SyntheticModel();
  const int node = 2;
  const JointPositions truth = PoseInBlock(model, node, 11);
  const WeakPerspectiveCamera camera = TestCamera(0.4);
  ReconstructOptions options;
  options.prior_weight = 20;
  options.max_bases = 8;
  options.tolerance = 0;
  auto run = [&](const Observation& o, double penalty) {
    ReconstructOptions with = options;
    with.basis_penalty = penalty;
    ReconstructResult r;
    EXPECT_TRUE(Reconstruct(with, model, o, &r));
    return r;
  };
  // Exact 2D: every basis the selection makes is kept, the result is the same.
  Observation exact;
  exact.keypoints_in_image = camera.Project(truth);
  const ReconstructResult all = run(exact, 0), cp = run(exact, 2);
  EXPECT_EQ(cp.selected_bases, all.selected_bases);
  EXPECT_LT((cp.joints_in_model - all.joints_in_model).cwiseAbs().maxCoeff(), 1e-9);
  // Noisy 2D (10 px on a figure of about 250): fewer bases, a larger 2D error; a huge penalty keeps one.
  Observation noisy = exact;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> px(0, 10);
  for (int l = 0; l < kNumJoints; ++l) noisy.keypoints_in_image.col(l) += Eigen::Vector2d(px(rng), px(rng));
  const ReconstructResult noisy_all = run(noisy, 0), noisy_cp = run(noisy, 2), noisy_one = run(noisy, 100);
  EXPECT_EQ(static_cast<int>(noisy_all.selected_bases.size()), options.max_bases);
  EXPECT_LT(noisy_cp.selected_bases.size(), noisy_all.selected_bases.size());
  EXPECT_GE(noisy_cp.reprojection_rmse, noisy_all.reprojection_rmse);
  EXPECT_EQ(noisy_one.selected_bases.size(), 1u);
  ReconstructOptions bad = options;
  bad.basis_penalty = -1;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_NE(why.find("basis_penalty"), std::string::npos) << why;
}

TEST(Reconstruct, EveryMethodRunsAndIsDeterministicAndThreadSafe) {
  const ReconstructionModel& model = SyntheticModel();
  std::mt19937_64 rng(9);
  const auto poses = SyntheticMotion(SyntheticFamily::kWalk, 6, rng);
  for (const std::string method : {"plcr", "sparse", "ramakrishna", "ramakrishna_2cam", "sparse_prior", "plcr_prior",
                                   "plcr_lambda_0.1", "default"}) {
    ReconstructOptions options;
    ASSERT_TRUE(ReconstructOptionsForMethod(method, &options)) << method;
    std::vector<ReconstructResult> serial(poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      Observation o;
      o.keypoints_in_image = TestCamera(0.3 * i).Project(poses[i]);
      ASSERT_TRUE(Reconstruct(options, model, o, &serial[i]))
          << method << ": " << TerminationName(serial[i].termination);
      EXPECT_TRUE(serial[i].joints_in_model.allFinite());
      EXPECT_LE(static_cast<int>(serial[i].selected_bases.size()), options.max_bases);
      EXPECT_GT(serial[i].camera.scale, 0);
    }
    // Two threads on the same model give the serial results exactly.
    std::vector<ReconstructResult> parallel(poses.size());
    auto work = [&](size_t begin) {
      for (size_t i = begin; i < poses.size(); i += 2) {
        Observation o;
        o.keypoints_in_image = TestCamera(0.3 * i).Project(poses[i]);
        Reconstruct(options, model, o, &parallel[i]);
      }
    };
    std::thread t0(work, 0), t1(work, 1);
    t0.join();
    t1.join();
    for (size_t i = 0; i < poses.size(); ++i) {
      EXPECT_EQ(parallel[i].joints_in_model, serial[i].joints_in_model) << method;
      EXPECT_EQ(parallel[i].selected_bases, serial[i].selected_bases) << method;
    }
  }
  ReconstructOptions options;
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr_lambda_x", &options));
  EXPECT_FALSE(ReconstructOptionsForMethod("nope", &options));
}

// Adaptive locality (ReconstructOptions::locality_widen): the penalty is
// scaled by exp(-widen x relative residual), so a huge widen removes it and
// an anchored run over the whole tree picks what the anchor-free run picks.
TEST(Reconstruct, AdaptiveLocalityFadesThePenaltyWhileTheFitIsPoor) {
  const ReconstructionModel& model = SyntheticModel();
  std::mt19937_64 rng(21);
  const auto poses = SyntheticMotion(SyntheticFamily::kJump, 6, rng);
  ReconstructOptions local;
  ASSERT_TRUE(ReconstructOptionsForMethod("plcr:dM=100:lambda=0.5", &local));
  ReconstructOptions faded = local;
  faded.locality_widen = 1e9;
  ReconstructOptions free = local;
  free.method = ReconstructMethod::kSparse;
  int differ_with_locality = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    Observation o;
    o.keypoints_in_image = TestCamera(0.5 * i).Project(poses[i]);
    ReconstructResult a, b, c;
    ASSERT_TRUE(Reconstruct(local, model, o, &a));
    ASSERT_TRUE(Reconstruct(faded, model, o, &b));
    ASSERT_TRUE(Reconstruct(free, model, o, &c));
    EXPECT_GE(b.anchor_node, 0);
    EXPECT_EQ(b.selected_bases, c.selected_bases) << "pose " << i;
    EXPECT_LT((b.joints_in_model - c.joints_in_model).cwiseAbs().maxCoeff(), 1e-9) << "pose " << i;
    if (a.selected_bases != c.selected_bases) ++differ_with_locality;
  }
  // Without the fading the penalty changes the picks (else the test shows nothing).
  EXPECT_GT(differ_with_locality, 0);
  ReconstructOptions bad = local;
  bad.locality_widen = -1;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_NE(why.find("locality_widen"), std::string::npos) << why;
  EXPECT_TRUE(ReconstructOptionsForMethod("plcr_hybrid:widen=20", &bad));
  EXPECT_DOUBLE_EQ(bad.locality_widen, 20);
}

TEST(Reconstruct, LimbConstraintHoldsForRamakrishna) {
  const ReconstructionModel& model = SyntheticModel();
  std::mt19937_64 rng(10);
  const auto poses = SyntheticMotion(SyntheticFamily::kJump, 3, rng);
  ReconstructOptions options;
  ASSERT_TRUE(ReconstructOptionsForMethod("ramakrishna", &options));
  for (const auto& pose : poses) {
    Observation o;
    o.keypoints_in_image = TestCamera(2.0).Project(pose);
    ReconstructResult r;
    ASSERT_TRUE(Reconstruct(options, model, o, &r));
    double sum = 0;
    for (const Bone& b : Bones())
      sum += (r.joints_in_model.col(b.child) - r.joints_in_model.col(b.parent)).squaredNorm();
    EXPECT_NEAR(sum, model.sum_squared_bone_length(), 1e-6 * model.sum_squared_bone_length());
  }
}

TEST(Reconstruct, FramesThatCannotBeReconstructedAreReportedNotGuessed) {
  const ReconstructionModel& model = SyntheticModel();
  ReconstructOptions options;
  ReconstructResult r;
  Observation few;
  few.keypoints_in_image = TestCamera(0).Project(SyntheticPose(SyntheticPoseAngles{}));
  few.weights.setZero();
  few.weights.head<3>().setOnes();
  EXPECT_FALSE(Reconstruct(options, model, few, &r));
  EXPECT_EQ(std::string(TerminationName(r.termination)), "too_few_joints");
  EXPECT_FALSE(r.joints_in_model.allFinite());

  Observation same;  // every point identical
  same.keypoints_in_image.setConstant(100);
  EXPECT_FALSE(Reconstruct(options, model, same, &r));
  EXPECT_EQ(std::string(TerminationName(r.termination)), "degenerate_points");

  Observation line;
  for (int l = 0; l < kNumJoints; ++l) line.keypoints_in_image.col(l) << 10 * l, 5 * l;
  EXPECT_FALSE(Reconstruct(options, model, line, &r));
  EXPECT_EQ(std::string(TerminationName(r.termination)), "degenerate_points");

  Observation nan = few;
  nan.weights.setOnes();
  nan.keypoints_in_image(0, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(Reconstruct(options, model, nan, &r));
  EXPECT_EQ(std::string(TerminationName(r.termination)), "non_finite_input");

  // Extreme scales and offsets still give finite poses.
  for (double scale : {1e-4, 1e4}) {
    Observation o;
    WeakPerspectiveCamera c = TestCamera(0.4);
    c.scale *= scale;
    c.translation << 1e6, -1e6;
    o.keypoints_in_image = c.Project(SyntheticPose(SyntheticPoseAngles{}));
    ASSERT_TRUE(Reconstruct(options, model, o, &r)) << scale;
    EXPECT_TRUE(r.joints_in_model.allFinite());
  }
}

}  // namespace
}  // namespace plcr
