#include "skeleton/skeleton.h"
#include "skeleton/synthetic.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace plcr {
namespace {

TEST(Skeleton, NamesAndParents) {
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(JointFromName(JointName(j)), j);
    if (j > 0) {
      EXPECT_LT(JointParent(j), j);
    }
  }
  EXPECT_EQ(JointParent(kWaist), -1);
  EXPECT_EQ(JointParent(kRShoulder), kChest);
  EXPECT_EQ(JointParent(kLAnkle), kLKnee);
  EXPECT_EQ(JointName(kHeadTop), "head_top");
  EXPECT_FALSE(JointFromName("elbow").has_value());
  EXPECT_TRUE(IsLeftJoint(kLHip));
  EXPECT_TRUE(IsRightJoint(kRWrist));
  EXPECT_FALSE(IsLeftJoint(kChest));
}

TEST(Skeleton, PoseVectorLayout) {
  JointPositions j = JointPositions::Random();
  const PoseVector v = ToPoseVector(j);
  EXPECT_EQ(v[3 * kRElbow + 1], j(1, kRElbow));
  EXPECT_EQ(ToJointPositions(v), j);
}

TEST(Skeleton, CanonicalFrameRemovesTranslationAndHeading) {
  SyntheticPoseAngles a;
  a.r_hip_flex = 0.4;
  a.l_elbow_flex = 1.0;
  a.heading = 0.0;
  const JointPositions reference = ToCanonicalFrame(SyntheticPose(a, Eigen::Vector3d(0, 90, 0)));
  EXPECT_NEAR(reference.col(kWaist).norm(), 0.0, 1e-12);
  const Eigen::Vector3d across = reference.col(kLHip) - reference.col(kRHip);
  EXPECT_GT(across.x(), 0.0);
  EXPECT_NEAR(across.z(), 0.0, 1e-12);
  // The subject faces +z: the head_top (offset forward) is in front of the head.
  EXPECT_GT(reference(2, kHeadTop), reference(2, kHead));
  for (double heading : {0.7, 2.5, -2.0, 3.1}) {
    a.heading = heading;
    const JointPositions moved = SyntheticPose(a, Eigen::Vector3d(120, 80, -40));
    EXPECT_LT((ToCanonicalFrame(moved) - reference).cwiseAbs().maxCoeff(), 1e-9) << heading;
  }
}

TEST(Skeleton, NormalizerGivesMeanBoneLengths) {
  std::mt19937_64 rng(7);
  std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 50, rng);
  // Different subject sizes: scale each pose about its waist.
  std::uniform_real_distribution<double> scale(0.85, 1.15);
  for (auto& p : poses) {
    const Eigen::Vector3d waist = p.col(kWaist);
    p = ((p.colwise() - waist) * scale(rng)).colwise() + waist;
  }
  const SkeletonNormalizer normalizer = SkeletonNormalizer::Fit(poses);
  // Hand check of one mean: the synthetic thigh is 42 cm times the mean scale.
  double mean_scale = 0;
  for (const auto& p : poses) mean_scale += (p.col(kRKnee) - p.col(kRHip)).norm() / 42.0;
  mean_scale /= poses.size();
  EXPECT_NEAR(normalizer.mean_bone_length()[kRKnee - 1], 42.0 * mean_scale, 1e-9);
  for (const auto& p : poses) {
    const JointPositions n = normalizer.Normalize(p);
    for (const Bone& b : Bones())
      EXPECT_NEAR((n.col(b.child) - n.col(b.parent)).norm(), normalizer.mean_bone_length()[b.child - 1], 1e-9);
    // Non-rigid bones keep their direction.
    const Eigen::Vector3d before = (p.col(kLElbow) - p.col(kLShoulder)).normalized();
    const Eigen::Vector3d after = (n.col(kLElbow) - n.col(kLShoulder)).normalized();
    EXPECT_GT(before.dot(after), 1.0 - 1e-12);
    // Normalizing twice changes nothing.
    EXPECT_LT((normalizer.Normalize(n) - n).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Skeleton, NormalizerKeepsTorsoTwist) {
  std::mt19937_64 rng(3);
  const std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 40, rng);
  const SkeletonNormalizer normalizer = SkeletonNormalizer::Fit(poses);
  SyntheticPoseAngles a;
  a.torso_twist = 0.35;
  const JointPositions n = normalizer.Normalize(ToCanonicalFrame(SyntheticPose(a)));
  const Eigen::Vector3d hips = n.col(kLHip) - n.col(kRHip);
  const Eigen::Vector3d shoulders = n.col(kLShoulder) - n.col(kRShoulder);
  const double twist = std::atan2(-shoulders.z(), shoulders.x()) - std::atan2(-hips.z(), hips.x());
  EXPECT_NEAR(twist, 0.35, 0.02);
}

TEST(Skeleton, ChestWaistDistance) {
  const JointPositions p = SyntheticPose(SyntheticPoseAngles{});
  EXPECT_NEAR(ChestWaistDistance(p), 32.0, 1e-9);  // 12 + 20 cm in the synthetic rig
}

}  // namespace
}  // namespace plcr
