#include "reconstruct/camera_space.h"

#include <numbers>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace plcr {

bool PinholeIntrinsics::Check(std::string* error) const {
  if (!(std::isfinite(focal_px) && focal_px > 0)) {
    if (error) *error = fmt::format("the focal length must be a positive number of pixels, got {}", focal_px);
    return false;
  }
  if (!principal_point_px.allFinite()) {
    if (error) *error = "the principal point must be finite";
    return false;
  }
  return true;
}

double FocalPxFrom35mm(double f35_mm, int width, int height) {
  constexpr double kFullFrameDiagonalMm = 43.2666;  // hypot(36, 24)
  return f35_mm * std::hypot(static_cast<double>(width), static_cast<double>(height)) / kFullFrameDiagonalMm;
}

double FocalFromHorizontalFov(double fov_deg, int width_px) {
  return 0.5 * width_px / std::tan(0.5 * fov_deg * std::numbers::pi / 180);
}

PoseInCamera PoseInCameraFromWeak(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                                  const PinholeIntrinsics& intrinsics) {
  PoseInCamera pose;
  pose.camera_from_model = camera.rotation;
  const double depth = intrinsics.focal_px / (camera.scale / kMetresPerModelUnit);
  const Eigen::Vector2d waist_px = camera.Projection() * joints_in_model.col(kWaist) + camera.translation;
  const Eigen::Vector2d ray = (waist_px - intrinsics.principal_point_px) / intrinsics.focal_px;
  pose.waist_in_camera = Eigen::Vector3d(ray.x() * depth, ray.y() * depth, depth);
  return pose;
}

JointPositions JointsInCamera(const JointPositions& joints_in_model, const PoseInCamera& pose) {
  JointPositions out;
  for (int l = 0; l < kNumJoints; ++l)
    out.col(l) = pose.waist_in_camera + kMetresPerModelUnit * (pose.camera_from_model *
                                                               (joints_in_model.col(l) - joints_in_model.col(kWaist)));
  return out;
}

Keypoints2D ProjectPinhole(const JointPositions& joints_in_camera, const PinholeIntrinsics& intrinsics) {
  Keypoints2D uv;
  for (int l = 0; l < kNumJoints; ++l) {
    const Eigen::Vector3d& p = joints_in_camera.col(l);
    uv.col(l) = intrinsics.focal_px * p.head<2>() / p.z() + intrinsics.principal_point_px;
  }
  return uv;
}

namespace {

// Weighted perspective residuals (2 per observed joint) and their sum of squares;
// infinity when a joint is not in front of the camera.
double Residuals(const JointPositions& joints_in_model, const PoseInCamera& pose, const Observation& observation,
                 const PinholeIntrinsics& intrinsics, Eigen::VectorXd* residuals) {
  const JointPositions in_camera = JointsInCamera(joints_in_model, pose);
  residuals->setZero(2 * kNumJoints);
  double sum = 0;
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = observation.weights[l];
    if (!(w > 0)) continue;
    const Eigen::Vector3d& p = in_camera.col(l);
    if (!(p.z() > 1e-3)) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d r = std::sqrt(w) * (intrinsics.focal_px * p.head<2>() / p.z() +
                                              intrinsics.principal_point_px - observation.keypoints_in_image.col(l));
    residuals->segment<2>(2 * l) = r;
    sum += r.squaredNorm();
  }
  return sum;
}

PoseInCamera Perturbed(const PoseInCamera& pose, const Eigen::Matrix<double, 6, 1>& delta) {
  PoseInCamera out = pose;
  const Eigen::Vector3d omega = delta.head<3>();
  if (omega.norm() > 0)
    out.camera_from_model =
        Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix() * pose.camera_from_model;
  out.waist_in_camera += delta.tail<3>();
  return out;
}

}  // namespace

PoseInCamera FitPerspective(const JointPositions& joints_in_model, const PoseInCamera& start,
                            const Observation& observation, const PinholeIntrinsics& intrinsics) {
  PoseInCamera pose = start;
  Eigen::VectorXd r, r_step;
  double cost = Residuals(joints_in_model, pose, observation, intrinsics, &r);
  double weight = 0;
  for (int l = 0; l < kNumJoints; ++l) weight += observation.weights[l] > 0 ? observation.weights[l] : 0.0;
  auto finish = [&](int iterations) {
    pose.iterations = iterations;
    pose.reprojection_rmse_px = weight > 0 ? std::sqrt(cost / weight) : 0;
    return pose;
  };
  if (!std::isfinite(cost) || weight <= 0) return finish(0);
  double lambda = 1e-3;
  int iteration = 0;
  for (; iteration < 50; ++iteration) {
    // Forward differences: 6 parameters, steps of 1e-6 rad and 1e-6 m scaled by depth.
    Eigen::Matrix<double, Eigen::Dynamic, 6> jacobian(2 * kNumJoints, 6);
    const double depth = std::max(pose.waist_in_camera.z(), 1e-3);
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
      const double h = k < 3 ? 1e-6 : 1e-6 * depth;
      delta[k] = h;
      Residuals(joints_in_model, Perturbed(pose, delta), observation, intrinsics, &r_step);
      jacobian.col(k) = (r_step - r) / h;
    }
    const Eigen::Matrix<double, 6, 6> jtj = jacobian.transpose() * jacobian;
    const Eigen::Matrix<double, 6, 1> jtr = jacobian.transpose() * r;
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, 6, 6> a = jtj;
      a.diagonal() += lambda * (jtj.diagonal().array() + 1e-12).matrix();
      const Eigen::Matrix<double, 6, 1> step = -a.ldlt().solve(jtr);
      if (!step.allFinite()) break;
      const PoseInCamera candidate = Perturbed(pose, step);
      const double candidate_cost = Residuals(joints_in_model, candidate, observation, intrinsics, &r_step);
      if (candidate_cost < cost) {
        const double gain = cost - candidate_cost;
        pose = candidate;
        r = r_step;
        cost = candidate_cost;
        lambda = std::max(lambda / 3, 1e-9);
        improved = true;
        if (gain < 1e-10 * std::max(cost, 1e-12)) return finish(iteration + 1);
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return finish(iteration);
}

JointPositions WorldFrame::ToWorld(const JointPositions& joints_in_camera) const {
  JointPositions out;
  for (int l = 0; l < kNumJoints; ++l) out.col(l) = ToWorld(Eigen::Vector3d(joints_in_camera.col(l)));
  return out;
}

WorldFrame MakeWorldFrame(const Eigen::Vector3d& up_in_camera, double floor_offset) {
  const Eigen::Vector3d y = up_in_camera.normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(y) * y;
  if (x.norm() < 1e-6)
    x = Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ().dot(y) * y;  // looking straight down or up
  x.normalize();
  const Eigen::Vector3d z = x.cross(y);
  WorldFrame frame;
  frame.world_from_camera.row(0) = x;
  frame.world_from_camera.row(1) = y;
  frame.world_from_camera.row(2) = z;
  // A point p of the camera frame is at height y . p - floor_offset above the floor.
  frame.camera_in_world = Eigen::Vector3d(0, -floor_offset, 0);
  return frame;
}

void GroundEstimator::Add(const Eigen::Matrix3d& camera_from_model, const JointPositions& joints_in_camera) {
  up_sum_ += camera_from_model.col(1);
  ankles_in_camera_.emplace_back(joints_in_camera.col(kLAnkle), joints_in_camera.col(kRAnkle));
}

std::optional<WorldFrame> GroundEstimator::Estimate() const {
  if (ankles_in_camera_.empty() || !(up_sum_.norm() > 0)) return std::nullopt;
  const Eigen::Vector3d up = up_sum_.normalized();
  std::vector<double> lowest;
  lowest.reserve(ankles_in_camera_.size());
  for (const auto& [left, right] : ankles_in_camera_) lowest.push_back(std::min(up.dot(left), up.dot(right)));
  const size_t middle = lowest.size() / 2;
  std::nth_element(lowest.begin(), lowest.begin() + static_cast<std::ptrdiff_t>(middle), lowest.end());
  const double floor_offset = lowest[middle] - kAnkleAboveFloorMetres;
  return MakeWorldFrame(up, floor_offset);
}

}  // namespace plcr
