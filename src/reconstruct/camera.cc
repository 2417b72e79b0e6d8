#include "reconstruct/camera.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>

namespace plcr {

Keypoints2D WeakPerspectiveCamera::Project(const JointPositions& joints_in_model) const {
  return (Projection() * joints_in_model).colwise() + translation;
}

double ReprojectionError(const WeakPerspectiveCamera& camera, const JointPositions& joints_in_model,
                         const Observation& observation) {
  const Keypoints2D diff = camera.Project(joints_in_model) - observation.keypoints_in_image;
  return (diff.colwise().squaredNorm().transpose().array() * observation.weights.array()).sum();
}

void ProjectToWeakPerspective(const Eigen::Matrix<double, 2, 3>& affine, double* scale, Eigen::Matrix3d* rotation) {
  // Closed form: with S = M M^T = V diag(l) V^T, the nearest rows are
  // S^-1/2 M and s the mean of sqrt(l). The SVD below is the fallback for a
  // (nearly) rank-one M.
  const Eigen::Matrix2d gram = affine * affine.transpose();
  const double a = gram(0, 0), b = gram(0, 1), c = gram(1, 1);
  const double mid = 0.5 * (a + c), radius = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  const double l1 = mid + radius, l2 = mid - radius;
  if (l2 > 1e-10 * l1 && l1 > 0) {
    Eigen::Vector2d v1 =
        std::abs(b) > 1e-300 ? Eigen::Vector2d(b, l1 - a) : (a >= c ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1));
    v1.normalize();
    const Eigen::Vector2d v2(-v1.y(), v1.x());
    const double r1 = std::sqrt(l1), r2 = std::sqrt(l2);
    const Eigen::Matrix2d inverse_root = v1 * v1.transpose() / r1 + v2 * v2.transpose() / r2;
    const Eigen::Matrix<double, 2, 3> rows = inverse_root * affine;
    *scale = 0.5 * (r1 + r2);
    rotation->row(0) = rows.row(0);
    rotation->row(1) = rows.row(1);
    rotation->row(2) = rows.row(0).cross(rows.row(1));
    return;
  }
  Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(affine, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix<double, 2, 3> rows = svd.matrixU() * svd.matrixV().leftCols<2>().transpose();
  *scale = 0.5 * (svd.singularValues()[0] + svd.singularValues()[1]);
  rotation->row(0) = rows.row(0);
  rotation->row(1) = rows.row(1);
  rotation->row(2) = rows.row(0).cross(rows.row(1));
}

namespace {

struct Centred {
  Eigen::Vector3d mean3 = Eigen::Vector3d::Zero();
  Eigen::Vector2d mean2 = Eigen::Vector2d::Zero();
  double total_weight = 0;
};

Centred WeightedMeans(const JointPositions& joints, const Observation& o) {
  Centred c;
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = o.weights[l];
    if (w <= 0) continue;
    c.mean3 += w * joints.col(l);
    c.mean2 += w * o.keypoints_in_image.col(l);
    c.total_weight += w;
  }
  if (c.total_weight > 0) {
    c.mean3 /= c.total_weight;
    c.mean2 /= c.total_weight;
  }
  return c;
}

}  // namespace

bool CameraFromMoments(const Eigen::Matrix3d& jj, const Eigen::Matrix<double, 2, 3>& pj, double* scale,
                       Eigen::Matrix3d* rotation) {
  // M = PJ^T (JJ^T)^-1, with the pseudo-inverse for (nearly) planar points.
  const double trace = jj.trace();
  if (!(trace > 0)) return false;
  Eigen::Matrix<double, 2, 3> affine;
  if (jj.determinant() > 1e-9 * trace * trace * trace) {
    affine = pj * jj.inverse();
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(jj);
    const Eigen::Vector3d values = eig.eigenvalues();
    if (!(values[2] > 0) || values[1] <= 1e-12 * values[2]) return false;  // collinear or one point
    Eigen::Vector3d inverse;
    for (int k = 0; k < 3; ++k) inverse[k] = values[k] > 1e-9 * values[2] ? 1.0 / values[k] : 0.0;
    affine = pj * eig.eigenvectors() * inverse.asDiagonal() * eig.eigenvectors().transpose();
  }
  if (!affine.allFinite()) return false;
  ProjectToWeakPerspective(affine, scale, rotation);
  return *scale > 0 && std::isfinite(*scale);
}

bool FitCamera(const JointPositions& joints, const Observation& o, WeakPerspectiveCamera* camera) {
  if (o.NumObserved() < 3) return false;
  const Centred c = WeightedMeans(joints, o);
  Eigen::Matrix3d jj = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 2, 3> pj = Eigen::Matrix<double, 2, 3>::Zero();
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = o.weights[l];
    if (w <= 0) continue;
    const Eigen::Vector3d x = joints.col(l) - c.mean3;
    const Eigen::Vector2d p = o.keypoints_in_image.col(l) - c.mean2;
    jj += w * x * x.transpose();
    pj += w * p * x.transpose();
  }
  WeakPerspectiveCamera fitted;
  if (!CameraFromMoments(jj, pj, &fitted.scale, &fitted.rotation)) return false;
  fitted.translation = c.mean2 - fitted.Projection() * c.mean3;
  *camera = fitted;
  return true;
}

bool FitCameraFixedScale(const JointPositions& joints, const Observation& o, double scale,
                         WeakPerspectiveCamera* camera) {
  // The rotation of the free fit, the given scale, T from the weighted means.
  if (!FitCamera(joints, o, camera)) return false;
  const Centred c = WeightedMeans(joints, o);
  camera->scale = scale;
  camera->translation = c.mean2 - camera->Projection() * c.mean3;
  return true;
}

const std::array<int, 6>& TorsoJoints() {
  static const std::array<int, 6> joints = {kWaist, kRHip, kLHip, kRShoulder, kLShoulder, kNeck};
  return joints;
}

int PlanarCameraCandidates(const JointPositions& joints, const Observation& observation,
                           const std::array<int, 6>& subset, std::array<WeakPerspectiveCamera, 2>* candidates) {
  Observation o = observation;
  o.weights.setZero();
  for (int j : subset) o.weights[j] = observation.weights[j];
  if (o.NumObserved() < 3) return 0;
  const Centred c = WeightedMeans(joints, o);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int j : subset)
    if (o.weights[j] > 0) scatter += o.weights[j] * (joints.col(j) - c.mean3) * (joints.col(j) - c.mean3).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  if (!(eig.eigenvalues()[1] > 1e-12 * eig.eigenvalues()[2])) return 0;
  // Plane axes e1, e2 (largest spread) and normal e3.
  const Eigen::Vector3d e1 = eig.eigenvectors().col(2), e2 = eig.eigenvectors().col(1), e3 = eig.eigenvectors().col(0);
  Eigen::Matrix2d aa = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d pa = Eigen::Matrix2d::Zero();
  for (int j : subset) {
    const double w = o.weights[j];
    if (w <= 0) continue;
    const Eigen::Vector3d x = joints.col(j) - c.mean3;
    const Eigen::Vector2d a(x.dot(e1), x.dot(e2));
    aa += w * a * a.transpose();
    pa += w * (o.keypoints_in_image.col(j) - c.mean2) * a.transpose();
  }
  const Eigen::Matrix2d affine2 = pa * aa.inverse();
  if (!affine2.allFinite()) return 0;
  // Complete M = A [e1 e2]^T + c e3^T with rows of equal norm, orthogonal:
  // c1^2 - c2^2 = |a2|^2 - |a1|^2 and c1 c2 = -a1.a2.
  const double alpha = affine2.row(0).squaredNorm(), beta = affine2.row(1).squaredNorm();
  const double gamma = affine2.row(0).dot(affine2.row(1));
  const double u = 0.5 * ((beta - alpha) + std::sqrt((beta - alpha) * (beta - alpha) + 4 * gamma * gamma));
  double c1 = std::sqrt(std::max(u, 0.0)), c2;
  if (c1 > 1e-9 * std::sqrt(alpha + beta))
    c2 = -gamma / c1;
  else {
    c1 = 0;
    c2 = std::sqrt(std::max(alpha - beta, 0.0));
  }
  Eigen::Matrix<double, 3, 2> plane;
  plane.col(0) = e1;
  plane.col(1) = e2;
  int count = 0;
  for (double sign : {1.0, -1.0}) {
    const Eigen::Matrix<double, 2, 3> m = affine2 * plane.transpose() + sign * Eigen::Vector2d(c1, c2) * e3.transpose();
    WeakPerspectiveCamera& camera = (*candidates)[count];
    ProjectToWeakPerspective(m, &camera.scale, &camera.rotation);
    if (!(camera.scale > 0) || !std::isfinite(camera.scale)) continue;
    camera.translation = c.mean2 - camera.Projection() * c.mean3;
    ++count;
  }
  return count;
}

}  // namespace plcr
