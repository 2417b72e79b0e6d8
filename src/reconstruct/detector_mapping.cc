#include "reconstruct/detector_mapping.h"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <cmath>

namespace plcr {
namespace {

// The parameter group of a joint (-1: no offset) and whether it is the
// mirror image (left side: x negated).
int GroupOf(int joint, bool* mirrored) {
  *mirrored = false;
  switch (joint) {
    case kWaist: return 0;
    case kNeck: return 1;
    case kHead: return 2;
    case kHeadTop: return 3;
    case kRShoulder: return 4;
    case kLShoulder: *mirrored = true; return 4;
    case kRHip: return 5;
    case kLHip: *mirrored = true; return 5;
    default: return -1;
  }
}

// o_l = S_l p: the 3 x kParams selector of joint l.
Eigen::Matrix<double, 3, 18> Selector(int joint) {
  Eigen::Matrix<double, 3, 18> s = Eigen::Matrix<double, 3, 18>::Zero();
  bool mirrored = false;
  const int g = GroupOf(joint, &mirrored);
  if (g < 0) return s;
  s.block<3, 3>(0, 3 * g).setIdentity();
  if (mirrored) s(0, 3 * g) = -1;
  return s;
}

}  // namespace

bool HasKeypointOffset(int joint) {
  bool mirrored = false;
  return GroupOf(joint, &mirrored) >= 0;
}

bool KeypointOffsets::IsZero() const {
  for (const auto& o : offset_in_model)
    if (!o.isZero(0)) return false;
  return true;
}

Eigen::Matrix<double, 2, kNumJoints> ProjectedOffsets(const WeakPerspectiveCamera& camera,
                                                      const KeypointOffsets& offsets) {
  Eigen::Matrix<double, 2, kNumJoints> out;
  const Eigen::Matrix<double, 2, 3> p = camera.Projection();
  for (int l = 0; l < kNumJoints; ++l) out.col(l) = p * offsets.offset_in_model[l];
  return out;
}

Observation ToModelJoints(const Observation& observation, const WeakPerspectiveCamera& camera,
                          const KeypointOffsets& offsets) {
  Observation moved = observation;
  const Eigen::Matrix<double, 2, kNumJoints> shift = ProjectedOffsets(camera, offsets);
  for (int l = 0; l < kNumJoints; ++l)
    if (observation.weights[l] > 0) moved.keypoints_in_image.col(l) -= shift.col(l);
  return moved;
}

bool OffsetFitOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(ridge >= 0) || !std::isfinite(ridge)) return fail(fmt::format("ridge must be finite and >= 0, got {}", ridge));
  if (!(max_offset_cm > 0)) return fail(fmt::format("max_offset_cm must be > 0, got {}", max_offset_cm));
  return true;
}

void KeypointOffsetFitter::Add(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                               const Observation& observation) {
  if (!joints_in_model.allFinite()) return;
  double weight = 0;
  for (int l = 0; l < kNumJoints; ++l) weight += observation.weights[l] > 0 ? observation.weights[l] : 0;
  if (!(weight > 0)) return;
  const Eigen::Matrix<double, 2, 3> p = camera.Projection();
  // Residuals without translation, and their weighted mean (the translation
  // that best fits them): centring both sides eliminates it.
  Eigen::Matrix<double, 2, kNumJoints> r;
  Eigen::Vector2d mean_r = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 3, 18> mean_s = Eigen::Matrix<double, 3, 18>::Zero();
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = observation.weights[l] > 0 ? observation.weights[l] : 0;
    r.col(l) = observation.keypoints_in_image.col(l) - p * joints_in_model.col(l);
    if (w == 0) continue;
    mean_r += w / weight * r.col(l);
    mean_s += w / weight * Selector(l);
  }
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = observation.weights[l] > 0 ? observation.weights[l] : 0;
    if (w == 0) continue;
    const Eigen::Matrix<double, 2, 18> a = p * (Selector(l) - mean_s);
    const Eigen::Vector2d b = r.col(l) - mean_r;
    normal_ += w * a.transpose() * a;
    rhs_ += w * a.transpose() * b;
  }
  ++frames_;
}

KeypointOffsets KeypointOffsetFitter::Solve(const OffsetFitOptions& options) const {
  KeypointOffsets out;
  if (frames_ == 0) return out;
  const double scale = normal_.trace() / kParams;
  const Eigen::Matrix<double, kParams, kParams> a =
      normal_ + options.ridge * std::max(scale, 1e-12) * Eigen::Matrix<double, kParams, kParams>::Identity();
  const Eigen::Matrix<double, kParams, 1> params = a.ldlt().solve(rhs_);
  for (int l = 0; l < kNumJoints; ++l) {
    Eigen::Vector3d o = Selector(l) * params;
    if (!o.allFinite()) o.setZero();
    if (o.norm() > options.max_offset_cm) o *= options.max_offset_cm / o.norm();
    out.offset_in_model[l] = o;
  }
  return out;
}

}  // namespace plcr
