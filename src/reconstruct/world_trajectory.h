// Trajectories in the room (plcr video --frame): every reconstructed pose
// placed in the pinhole camera (depth from the weak camera's scale and the
// focal length, optionally refined with a perspective fit: camera_space.h),
// then in a world frame (y up, metres, the floor at y = 0, the origin on the
// floor below the camera) estimated from the first frames' feet and camera
// rotations (GroundEstimator). Eigen only (no TBB, no libav).
#pragma once

#include "reconstruct/camera_space.h"
#include "reconstruct/camera.h"

#include <optional>
#include <string>

namespace plcr {

enum class OutputFrame {
  kWorld,   // x right, y up, z towards the camera, metres, the floor at y = 0, the origin below the camera
  kCamera,  // the pinhole camera's: x right, y down, z forward, metres, the origin at the camera
  kView,    // the weak-perspective view frame of plcr before 2026-12-16 (ToViewFrame): cm, no depth
};
const char* OutputFrameName(OutputFrame frame);
std::optional<OutputFrame> OutputFrameFromName(const std::string& name);

struct WorldOptions {
  OutputFrame frame = OutputFrame::kWorld;
  // The camera's focal length in pixels; 0 = from fov_deg and the picture's
  // width. Else in [kMinFocalPx, kMaxFocalPx]: a 1-degree view of an 8K
  // picture is 4.4e5 px, a 1 px focal length sees 176 degrees of a 64 px one.
  double focal_px = 0;
  static constexpr double kMinFocalPx = 1, kMaxFocalPx = 1e6;
  // Horizontal field of view when focal_px is 0: 65 degrees, about a phone's
  // main camera (26 mm equivalent is 69 degrees; 16:9 video crops a little).
  double fov_deg = 65;
  // The 35 mm-equivalent focal length (mm) the video file's metadata gives
  // (plcr video fills it when focal_from_metadata and the file has one);
  // when focal_px is 0 it is used before fov_deg, by the picture's diagonal
  // (reconstruct/camera_space.h FocalPxFrom35mm). 0 = none.
  double focal_35mm_mm = 0;
  // plcr video: look for focal_35mm_mm in the video file (false when
  // --focal-px or --fov-deg is given: what the user says comes first).
  bool focal_from_metadata = true;
  bool perspective = true;  // refine every pose's rotation and position with a pinhole fit
  bool ground = true;       // false: no floor; world = the camera turned y up, origin at the camera
  // The floor is estimated from the first ground_frames reconstructed poses
  // (all tracks together); rows wait for it (or for the end of the input).
  int ground_frames = 60;
  bool Check(std::string* error) const;
};

// The camera's intrinsics for a picture of width x height pixels: focal_px,
// else focal_35mm_mm, else fov_deg.
PinholeIntrinsics IntrinsicsFor(const WorldOptions& options, int width, int height);

// One pose in the camera (metres): from the weak reading, refined by
// FitPerspective when options.perspective (observation: the 2D joints the
// reconstruction fitted, i.e. after a keypoint mapping).
PoseInCamera PlaceInCamera(const WorldOptions& options, const PinholeIntrinsics& intrinsics,
                           const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                           const Observation& observation);

// The world frame without a floor estimate (options.ground false): y up
// along the camera's -y, the origin at the camera.
WorldFrame LevelCameraFrame();

}  // namespace plcr
