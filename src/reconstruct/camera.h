// Weak-perspective camera (paper Eq. 1): p_l = s R_{1:2} j_l + T, fitted to
// 2D points by weighted least squares and projected onto s * (orthonormal
// rows). Eigen only.
#pragma once

#include "skeleton/observation.h"  // Observation, Keypoints2D
#include "skeleton/skeleton.h"

#include <Eigen/Core>

#include <array>

namespace plcr {

struct WeakPerspectiveCamera {
  double scale = 1.0;                                      // s > 0
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // camera_from_model; rows 0, 1 project
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();   // T, pixels

  // The 2 x 3 matrix s R_{1:2}.
  Eigen::Matrix<double, 2, 3> Projection() const { return scale * rotation.topRows<2>(); }
  Keypoints2D Project(const JointPositions& joints_in_model) const;
};

// Weighted squared reprojection error sum_l w_l |p_l - proj(j_l)|^2.
double ReprojectionError(const WeakPerspectiveCamera& camera, const JointPositions& joints_in_model,
                         const Observation& observation);

// Nearest rotation-times-scale to a 2 x 3 affine M (SVD; s = mean of the two
// singular values); the third rotation row completes a right-handed frame.
void ProjectToWeakPerspective(const Eigen::Matrix<double, 2, 3>& affine, double* scale, Eigen::Matrix3d* rotation);

// The scale and rotation of the weighted least-squares affine camera from
// centred second moments, jj = sum_l w_l x_l x_l^T and pj = sum_l w_l p_l x_l^T
// (x_l, p_l: 3D and 2D points minus their weighted means), then
// ProjectToWeakPerspective. False when the points span no more than a line.
bool CameraFromMoments(const Eigen::Matrix3d& jj, const Eigen::Matrix<double, 2, 3>& pj, double* scale,
                       Eigen::Matrix3d* rotation);

// Fits the camera to a 3D pose by weighted least squares on centred points,
// then ProjectToWeakPerspective; T from the weighted means. Needs >= 3
// observed joints spanning more than a line, else returns false.
bool FitCamera(const JointPositions& joints_in_model, const Observation& observation, WeakPerspectiveCamera* camera);

// The same with the scale held fixed: the free fit's rotation, the given
// scale, T refitted.
bool FitCameraFixedScale(const JointPositions& joints_in_model, const Observation& observation, double scale,
                         WeakPerspectiveCamera* camera);

// The torso joints used for the initial camera (waist, hips, shoulders, neck).
const std::array<int, 6>& TorsoJoints();

// The two cameras of the two-fold ambiguity of a (nearly) planar set of joints:
// the 2 x 2 affine of the points' own plane, completed out of plane with both
// signs. Fitted on the joints listed (typically TorsoJoints()). Returns how
// many candidates were found (0 when the points are degenerate).
int PlanarCameraCandidates(const JointPositions& joints_in_model, const Observation& observation,
                           const std::array<int, 6>& joints, std::array<WeakPerspectiveCamera, 2>* candidates);

}  // namespace plcr
