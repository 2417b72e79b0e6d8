// Where a person is in the room. Weak perspective has no depth, but its scale
// does: with a focal length, the waist's depth is z = f / (100 s) (s in pixels
// per model centimetre), and the waist's image position gives its x and y.
// Optionally refined with a perspective camera (the pose kept, its rotation
// and position fitted to the 2D joints). Then a world frame: y up (the model's
// up, +y, as the frames' camera rotations see it), the floor at y = 0 (the
// feet's lowest points), the origin on the floor below the camera. Eigen only.
//
// Frames: joints_in_camera is the pinhole camera's frame (x right, y down,
// z forward, metres); joints_in_world is x right (the camera's right in the
// floor plane), y up, z towards the camera (so a person in front of the
// camera has z < 0), metres.
#pragma once

#include "reconstruct/camera.h"
#include "skeleton/skeleton.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace plcr {

struct PinholeIntrinsics {
  double focal_px = 0;  // > 0, pixels
  Eigen::Vector2d principal_point_px = Eigen::Vector2d::Zero();
  bool Check(std::string* error) const;
};

// The focal length in pixels of a horizontal field of view over width_px.
double FocalFromHorizontalFov(double fov_deg, int width_px);

// The focal length in pixels of a picture width x height whose 35 mm
// equivalent focal length is f35_mm: by the diagonal, as the 35 mm
// equivalent is defined (a 36 x 24 mm frame, 43.27 mm diagonal):
// f35_mm * hypot(width, height) / 43.27.
double FocalPxFrom35mm(double f35_mm, int width, int height);

// The model's centimetres in metres.
inline constexpr double kMetresPerModelUnit = 0.01;
// How far the model's ankle joints are above the floor when a foot is flat on
// it (the CMU skeletons' ankle joint height, rounded): metres.
inline constexpr double kAnkleAboveFloorMetres = 0.08;

// A pose in the pinhole camera: rotation camera_from_model and the waist's position (metres).
struct PoseInCamera {
  Eigen::Matrix3d camera_from_model = Eigen::Matrix3d::Identity();
  Eigen::Vector3d waist_in_camera = Eigen::Vector3d::Zero();
  double reprojection_rmse_px = 0;  // perspective, over the observed joints (FitPerspective)
  int iterations = 0;
};

// From the weak-perspective reading: the camera's rotation, the waist at depth
// f / (100 s) on the ray through its image position.
PoseInCamera PoseInCameraFromWeak(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                                  const PinholeIntrinsics& intrinsics);

// The rotation and the waist's position that minimize the perspective
// reprojection error of the pose (kept as it is) to the observation's joints
// (Levenberg-Marquardt, 6 parameters, from `start`). Returns `start` (with its
// error) when no step lowers the error.
PoseInCamera FitPerspective(const JointPositions& joints_in_model, const PoseInCamera& start,
                            const Observation& observation, const PinholeIntrinsics& intrinsics);

// The joints in the camera frame, metres.
JointPositions JointsInCamera(const JointPositions& joints_in_model, const PoseInCamera& pose);

// Perspective projection of camera-frame points (metres) to pixels.
Keypoints2D ProjectPinhole(const JointPositions& joints_in_camera, const PinholeIntrinsics& intrinsics);

// p_world = world_from_camera * p_camera + camera_in_world.
struct WorldFrame {
  Eigen::Matrix3d world_from_camera = Eigen::Matrix3d::Identity();
  Eigen::Vector3d camera_in_world = Eigen::Vector3d::Zero();  // (0, camera height, 0)
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& p_in_camera) const {
    return world_from_camera * p_in_camera + camera_in_world;
  }
  JointPositions ToWorld(const JointPositions& joints_in_camera) const;
  double camera_height_m() const { return camera_in_world.y(); }
};

// The world frame whose +y is up_in_camera (a direction in the camera frame)
// and whose floor is at height floor_offset along it (up . p = floor_offset
// for points on the floor; negative when the floor is below the camera).
WorldFrame MakeWorldFrame(const Eigen::Vector3d& up_in_camera, double floor_offset);

// Collects reconstructed frames (of every person: one camera, one floor) and
// estimates the world frame: up = the mean over the frames of the model's up
// (+y) in the camera (camera_from_model * (0, 1, 0)), the floor = the median
// over the frames of the lower ankle's height along it, minus
// kAnkleAboveFloorMetres.
class GroundEstimator {
 public:
  void Add(const Eigen::Matrix3d& camera_from_model, const JointPositions& joints_in_camera);
  int frames() const { return static_cast<int>(ankles_in_camera_.size()); }
  // Needs at least one frame.
  std::optional<WorldFrame> Estimate() const;

 private:
  Eigen::Vector3d up_sum_ = Eigen::Vector3d::Zero();
  // Per frame: both ankles in the camera (their heights are taken along the final up).
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> ankles_in_camera_;
};

}  // namespace plcr
