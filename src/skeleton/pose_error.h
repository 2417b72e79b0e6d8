// The paper's error measures (Sec. 4): similarity Procrustes alignment,
// per-joint errors normalized by the chest-waist distance, the max-joint pose
// error, PA-MPJPE. Eigen only; in the skeleton layer so that the layers above
// (and their tests) measure a pose as the evaluation does.
#pragma once

#include "skeleton/skeleton.h"

#include <Eigen/Core>

namespace plcr {

// Aligns `source` to `target` by the similarity (proper rotation, uniform
// scale, translation) minimizing the sum of squared joint distances (Umeyama).
JointPositions AlignSimilarity(const JointPositions& source, const JointPositions& target);

struct PoseError {
  Eigen::Matrix<double, kNumJoints, 1> per_joint;  // |aligned - truth| / chest-waist(truth)
  double max_joint = 0;                            // the paper's (normalized) reconstruction error
  double mean_joint = 0;                           // mean per-joint error, same normalization
  // PA-MPJPE over the 17 Human3.6M-style joints (all but chest, which no
  // Human3.6M skeleton has): mean joint distance after a similarity alignment
  // on those joints, in the truth's units (cm for every rig: x 10 gives mm).
  double pa_mpjpe_17 = 0;
};

PoseError EvaluatePose(const JointPositions& reconstruction, const JointPositions& truth);

}  // namespace plcr
