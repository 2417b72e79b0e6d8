#include "skeleton/pose_error.h"

#include <Eigen/Geometry>

namespace plcr {

JointPositions AlignSimilarity(const JointPositions& source, const JointPositions& target) {
  const Eigen::Matrix3Xd src = source, dst = target;
  const Eigen::Matrix4d transform = Eigen::umeyama(src, dst, true);
  return (transform.topLeftCorner<3, 3>() * source).colwise() + transform.topRightCorner<3, 1>();
}

PoseError EvaluatePose(const JointPositions& reconstruction, const JointPositions& truth) {
  PoseError e;
  const double unit = ChestWaistDistance(truth);
  const JointPositions aligned = AlignSimilarity(reconstruction, truth);
  e.per_joint = (aligned - truth).colwise().norm().transpose() / unit;
  e.max_joint = e.per_joint.maxCoeff();
  e.mean_joint = e.per_joint.mean();
  // The 17 joints: every joint but chest.
  Eigen::Matrix<double, 3, kNumJoints - 1> src, dst;
  for (int l = 0, k = 0; l < kNumJoints; ++l) {
    if (l == kChest) continue;
    src.col(k) = reconstruction.col(l);
    dst.col(k) = truth.col(l);
    ++k;
  }
  const Eigen::Matrix4d transform = Eigen::umeyama(Eigen::Matrix3Xd(src), Eigen::Matrix3Xd(dst), true);
  const Eigen::Matrix3Xd aligned17 =
      (transform.topLeftCorner<3, 3>() * src).colwise() + transform.topRightCorner<3, 1>();
  e.pa_mpjpe_17 = (aligned17 - dst).colwise().norm().mean();
  return e;
}

}  // namespace plcr
