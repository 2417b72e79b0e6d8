// Detector keypoints are not mocap joints: OpenPose's Neck, MidHip and
// shoulders, and the ears and eyes the layout tables turn into head and
// head_top, sit elsewhere than the model's joints of those names. The mapping
// says where: the 2D point a detector gives for joint l is the projection of
// the model joint plus a fixed offset in the model's canonical frame (+y up,
// +x from the right hip to the left, facing +z; centimetres, as the model):
//   x_l = s R_{1:2} (X_l + o_l) + T.
// Offsets are learnt per layout from real detector output by alternating
// reconstruction and a linear least-squares fit of the offsets (the limbs'
// joints, elbows to ankles, keep offset 0 and fix the gauge; left and right
// are mirror images). Reconstruction with a mapping moves the observation by
// -s R_{1:2} o_l with the camera of a first pass, then reconstructs again.
// Eigen only (the JSON file is read and written by io/).
#pragma once

#include "reconstruct/camera.h"
#include "skeleton/skeleton.h"

#include <Eigen/Core>

#include <array>
#include <string>

namespace plcr {

// The joints whose offset is learnt: the torso and head joints where the
// detectors' definitions differ from the mocap's; the others keep 0.
bool HasKeypointOffset(int joint);

struct KeypointOffsets {
  std::string layout;                                       // "body25", "coco17", ... ("" = any)
  std::array<Eigen::Vector3d, kNumJoints> offset_in_model;  // cm, model frame
  KeypointOffsets() {
    for (auto& o : offset_in_model) o.setZero();
  }
  bool IsZero() const;
};

// What a detector with these offsets shows of a pose: per joint, the offset's
// projection s R_{1:2} o_l (no translation).
Eigen::Matrix<double, 2, kNumJoints> ProjectedOffsets(const WeakPerspectiveCamera& camera,
                                                      const KeypointOffsets& offsets);

// The observation moved to where the model's own joints would be seen:
// x_l - s R_{1:2} o_l for every observed joint.
Observation ToModelJoints(const Observation& observation, const WeakPerspectiveCamera& camera,
                          const KeypointOffsets& offsets);

struct OffsetFitOptions {
  // Ridge pulling every offset to 0, relative to the data's mean curvature
  // per parameter: the depth part, barely seen in frontal video, stays small.
  double ridge = 0.05;
  // No offset longer than this (cm): a bound against a bad fit.
  double max_offset_cm = 15;
  bool Check(std::string* error) const;
};

// Normal equations of the offsets over many reconstructed frames.
class KeypointOffsetFitter {
 public:
  // A frame: the reconstruction (joints, camera) and the detector's raw
  // observation. The per-frame translation is eliminated (the offsets are
  // fitted relative to the joints without one).
  void Add(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera, const Observation& observation);
  int frames() const { return frames_; }
  KeypointOffsets Solve(const OffsetFitOptions& options) const;

 private:
  static constexpr int kParams = 18;  // 6 groups x 3: waist, neck, head, head_top, shoulders, hips
  Eigen::Matrix<double, kParams, kParams> normal_ = Eigen::Matrix<double, kParams, kParams>::Zero();
  Eigen::Matrix<double, kParams, 1> rhs_ = Eigen::Matrix<double, kParams, 1>::Zero();
  int frames_ = 0;
};

}  // namespace plcr
