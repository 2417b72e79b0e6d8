#include "eval/metrics.h"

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
  return e;
}

}  // namespace plcr
