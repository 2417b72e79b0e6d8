#include "skeleton/pose_error.h"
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

}  // namespace
}  // namespace plcr
