// Body proportions at reconstruction time: the model's dictionary has one
// body (the training skeleton's bone lengths); a person has their own. From a
// reconstruction, the bone scales of every body group (skeleton.h,
// BodyGroupOfBone) that best explain the observed 2D joints with the pose's
// bone directions and the camera are a linear least-squares problem; the 2D
// joints can then be moved to what the model's body would show, reconstructed
// again, and the result given the person's own proportions.
// Eigen only.
#pragma once

#include "reconstruct/camera.h"
#include "skeleton/skeleton.h"

#include <array>

namespace plcr {

using BodyScales = std::array<double, kNumBodyGroups>;

inline BodyScales UnitBodyScales() {
  BodyScales s;
  s.fill(1.0);
  return s;
}

struct BodyFitOptions {
  // Weight of the prior pulling each group's scale to 1, relative to the
  // group's bones' full (unforeshortened) projected length: a group seen end
  // on is held by the prior, one seen side on by the 2D joints.
  double prior = 1.0;
  double min_scale = 0.7, max_scale = 1.4;
  bool Check(std::string* error) const;
};

// The scales (clamped to [min_scale, max_scale]) and the 2D translation of the
// waist that minimize sum_l w_l |x_l - (P X_l(scales) + t)|^2 + the prior, for
// P, the rotation and scale of `camera`, and X(scales) = ScaleBones(joints_in_model, scales).
BodyScales FitBodyScales(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                         const Observation& observation, const BodyFitOptions& options,
                         Eigen::Vector2d* waist_in_image = nullptr);

// Per bone, the scale of its body group.
std::array<double, kNumBones> BoneScales(const BodyScales& body);

// The observation moved by the 2D difference the body makes: what the model's
// body in the same pose and camera would show.
Observation ToModelBody(const Observation& observation, const JointPositions& joints_in_model,
                        const WeakPerspectiveCamera& camera, const BodyScales& body);

}  // namespace plcr
