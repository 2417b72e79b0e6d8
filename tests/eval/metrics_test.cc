#include "eval/metrics.h"
#include "eval/protocol.h"
#include "skeleton/synthetic.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>

namespace plcr {
namespace {

TEST(Metrics, SimilarityAlignmentRemovesRotationScaleTranslation) {
  SyntheticPoseAngles a;
  a.r_knee_flex = 0.8;
  a.l_shoulder_flex = 1.0;
  const JointPositions truth = SyntheticPose(a);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const JointPositions moved = ((2.5 * r * truth).colwise() + Eigen::Vector3d(10, -4, 7));
  const PoseError e = EvaluatePose(moved, truth);
  EXPECT_LT(e.max_joint, 1e-9);
  EXPECT_LT(e.mean_joint, 1e-9);
  EXPECT_LT(e.pa_mpjpe_17, 1e-9);
}

TEST(Metrics, PaMpjpeIsTheMeanDistanceOverTheSeventeenJointsWithoutChest) {
  const JointPositions truth = SyntheticPose(SyntheticPoseAngles{});
  // Chest alone wrong: not one of the 17, so PA-MPJPE stays 0 while the paper's error does not.
  JointPositions chest_off = truth;
  chest_off.col(kChest) += Eigen::Vector3d(0, 0, 30.0);
  EXPECT_LT(EvaluatePose(chest_off, truth).pa_mpjpe_17, 1e-9);
  EXPECT_GT(EvaluatePose(chest_off, truth).max_joint, 0.1);
  // Alternate joints 1 cm forward and 1 cm back: no similarity removes that,
  // so the mean error stays near 1 cm, and never above it (the fit only lowers it).
  JointPositions shifted = truth;
  for (int l = 0; l < kNumJoints; ++l) shifted(2, l) += (l % 2 == 0 ? 1.0 : -1.0);
  const double pa = EvaluatePose(shifted, truth).pa_mpjpe_17;
  EXPECT_LE(pa, 1.0 + 1e-9);
  EXPECT_GT(pa, 0.5);
}

TEST(Metrics, ErrorIsTheMaxJointOverChestWaist) {
  const JointPositions truth = SyntheticPose(SyntheticPoseAngles{});
  JointPositions wrong = truth;
  // Moving one joint by d moves the Procrustes fit a little; the max joint
  // error stays close to d / chest-waist and no larger.
  wrong.col(kLWrist) += Eigen::Vector3d(0, 0, 16.0);  // half the 32 cm chest-waist distance
  const PoseError e = EvaluatePose(wrong, truth);
  EXPECT_LE(e.max_joint, 0.5 + 1e-9);
  EXPECT_GT(e.max_joint, 0.3);
  Eigen::Index arg;
  e.per_joint.maxCoeff(&arg);
  EXPECT_EQ(arg, kLWrist);
  // A mirror image is not a proper rotation: it is not aligned away.
  JointPositions mirrored = truth;
  mirrored.row(0) *= -1;
  EXPECT_GT(EvaluatePose(mirrored, truth).max_joint, 0.1);
}

TEST(Protocol, CamerasAreSeededOrthonormalAndLookAtTheSubject) {
  const WeakPerspectiveCamera a = ProtocolCamera(1, 2, 3, 1.9), b = ProtocolCamera(1, 2, 3, 1.9);
  EXPECT_EQ(a.rotation, b.rotation);
  EXPECT_EQ(a.translation, b.translation);
  EXPECT_NE(ProtocolCamera(2, 2, 3, 1.9).rotation, a.rotation);
  double elevation_sum = 0;
  for (int i = 0; i < 2000; ++i) {
    const WeakPerspectiveCamera c = ProtocolCamera(7, 0, i, 1.9);
    EXPECT_LT((c.rotation * c.rotation.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(c.rotation.determinant(), 1.0, 1e-12);
    // World up projects upwards in the image (image y grows down) unless the camera is far above.
    const Eigen::Vector2d up = c.Projection() * Eigen::Vector3d::UnitY();
    EXPECT_LT(up.y(), 0.0);
    elevation_sum += std::asin(-c.rotation(2, 1)) * 180 / M_PI;  // forward . up = -sin(elevation)
  }
  EXPECT_NEAR(elevation_sum / 2000, 10.0, 1.0);  // N(10, 10) degrees
}

TEST(Protocol, NearestSubspacePathEndsInALeaf) {
  std::mt19937_64 rng(3);
  std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 150, rng);
  const auto more = SyntheticMotion(SyntheticFamily::kPunch, 150, rng);
  poses.insert(poses.end(), more.begin(), more.end());
  TrainOptions options;
  options.max_depth = 3;
  TrainSummary summary;
  const PoseModel model = TrainModel(poses, options, &summary);
  int same_leaf = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::vector<int> path = NearestSubspacePath(model, PrepareTrainingPose(model.skeleton, poses[i]));
    EXPECT_TRUE(model.nodes[path.back()].children.empty());
    EXPECT_EQ(path.front(), 0);
    same_leaf += path.back() == summary.leaf_of_pose[i];
  }
  // Nearest subspace mostly agrees with the clustering that built the tree.
  EXPECT_GT(same_leaf, static_cast<int>(poses.size() / 2));
}

}  // namespace
}  // namespace plcr
