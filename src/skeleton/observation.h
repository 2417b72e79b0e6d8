// The 2D joints of one frame as a detector (or a projection) gives them: the
// input of a reconstruction and of the overlay drawing, and what the keypoint
// readers return. Eigen only.
#pragma once

#include "skeleton/skeleton.h"

#include <Eigen/Core>

namespace plcr {

using Keypoints2D = Eigen::Matrix<double, 2, kNumJoints>;   // one column per joint, image pixels
using JointWeights = Eigen::Matrix<double, kNumJoints, 1>;  // 0 = missing

// 2D joints of one frame with a weight each (detector confidence; 0 = missing).
struct Observation {
  Keypoints2D keypoints_in_image = Keypoints2D::Zero();
  JointWeights weights = JointWeights::Ones();
  int NumObserved() const;
};

}  // namespace plcr
