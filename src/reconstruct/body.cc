#include "reconstruct/body.h"

#include <Eigen/Cholesky>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace plcr {

bool BodyFitOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(prior > 0) || !std::isfinite(prior))
    return fail(fmt::format("body prior must be finite and > 0, got {}", prior));
  if (!(min_scale > 0 && min_scale <= 1 && max_scale >= 1 && std::isfinite(max_scale)))
    return fail(fmt::format("body scale range must contain 1 and be positive, got [{}, {}]", min_scale, max_scale));
  return true;
}

std::array<double, kNumBones> BoneScales(const BodyScales& body) {
  std::array<double, kNumBones> scale;
  for (int b = 0; b < kNumBones; ++b) scale[b] = body[BodyGroupOfBone(b)];
  return scale;
}

BodyScales FitBodyScales(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                         const Observation& observation, const BodyFitOptions& options,
                         Eigen::Vector2d* waist_in_image) {
  constexpr int kUnknowns = kNumBodyGroups + 2;  // the scales, then the waist's image position
  const Eigen::Matrix<double, 2, 3> projection = camera.Projection();
  // Per joint, the image-plane contribution of each group's bones on its path
  // from the waist: x_l = waist + sum_g scale_g * a_lg.
  std::array<Eigen::Matrix<double, 2, kNumBodyGroups>, kNumJoints> along;
  Eigen::Matrix<double, kNumBodyGroups, 1> group_length_sq = Eigen::Matrix<double, kNumBodyGroups, 1>::Zero();
  along[kWaist].setZero();
  for (int child : JointsRootFirst()) {
    if (child == kWaist) continue;
    const int parent = JointParent(child);
    const int group = BodyGroupOfBone(child - 1);
    const Eigen::Vector3d bone = joints_in_model.col(child) - joints_in_model.col(parent);
    along[child] = along[parent];
    along[child].col(group) += projection * bone;
    group_length_sq[group] += camera.scale * camera.scale * bone.squaredNorm();
  }
  Eigen::Matrix<double, kUnknowns, kUnknowns> normal = Eigen::Matrix<double, kUnknowns, kUnknowns>::Zero();
  Eigen::Matrix<double, kUnknowns, 1> rhs = Eigen::Matrix<double, kUnknowns, 1>::Zero();
  double weight_sum = 0;
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = observation.weights[l];
    if (!(w > 0)) continue;
    Eigen::Matrix<double, 2, kUnknowns> row;
    row.leftCols<kNumBodyGroups>() = along[l];
    row.rightCols<2>().setIdentity();
    normal += w * row.transpose() * row;
    rhs += w * row.transpose() * observation.keypoints_in_image.col(l);
    weight_sum += w;
  }
  BodyScales body = UnitBodyScales();
  if (!(weight_sum > 0)) return body;
  // The prior: prior * (mean joint weight) * |full projected length|^2 * (scale - 1)^2 per group.
  const double mean_weight = weight_sum / kNumJoints;
  for (int g = 0; g < kNumBodyGroups; ++g) {
    const double mu = options.prior * mean_weight * std::max(group_length_sq[g], 1e-12);
    normal(g, g) += mu;
    rhs[g] += mu;
  }
  const Eigen::Matrix<double, kUnknowns, 1> solution = normal.ldlt().solve(rhs);
  if (!solution.allFinite()) return body;
  for (int g = 0; g < kNumBodyGroups; ++g) body[g] = std::clamp(solution[g], options.min_scale, options.max_scale);
  if (waist_in_image) {
    // The waist position that goes with the clamped scales.
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int l = 0; l < kNumJoints; ++l) {
      const double w = observation.weights[l];
      if (!(w > 0)) continue;
      Eigen::Vector2d predicted = Eigen::Vector2d::Zero();
      for (int g = 0; g < kNumBodyGroups; ++g) predicted += body[g] * along[l].col(g);
      sum += w * (observation.keypoints_in_image.col(l) - predicted);
    }
    *waist_in_image = sum / weight_sum;
  }
  return body;
}

Observation ToModelBody(const Observation& observation, const JointPositions& joints_in_model,
                        const WeakPerspectiveCamera& camera, const BodyScales& body) {
  const JointPositions scaled = ScaleBones(joints_in_model, BoneScales(body));
  Observation moved = observation;
  const Eigen::Matrix<double, 2, 3> projection = camera.Projection();
  for (int l = 0; l < kNumJoints; ++l)
    if (observation.weights[l] > 0)
      moved.keypoints_in_image.col(l) -= projection * (scaled.col(l) - joints_in_model.col(l));
  return moved;
}

}  // namespace plcr
