// The scene of plcr synth: a clip's poses (world, cm) seen by a camera, a
// weak-perspective one fitted to the motion or a pinhole camera in a room
// with the figure on a path, and per frame the joints in the image, the
// figure to draw and BODY_25 keypoints as a detector would give them (a
// keypoint mapping's offsets, noise, dropped keypoints, confidences); the
// ground truth as text (truth_3d.csv, the camera part of camera.json). The
// CLI draws the figure (video/) and writes the files.
#pragma once

#include "reconstruct/camera.h"
#include "reconstruct/detector_mapping.h"
#include "skeleton/observation.h"
#include "skeleton/skeleton.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace plcr {

enum class SynthCamera {
  kWeak,         // weak perspective, scale and centre fitted to the motion
  kPerspective,  // a pinhole camera camera_height_m above the floor (y = 0), the figure on `path`
};
enum class SynthPath {
  kTowards,  // from far_m to near_m, 0.3 m right of the axis
  kAcross,   // 5 m left to right at the middle distance
  kNone,     // the clip's own motion at the middle distance
};
const char* SynthCameraName(SynthCamera camera);  // "weak", "perspective"
std::optional<SynthCamera> SynthCameraFromName(const std::string& name);
const char* SynthPathName(SynthPath path);  // "towards", "across", "none"
std::optional<SynthPath> SynthPathFromName(const std::string& name);

struct SynthSceneOptions {
  int width = 640, height = 480;       // image pixels (even, 16 to 16384)
  double azimuth = 30, elevation = 8;  // degrees (perspective: elevation pitches the camera down)
  double noise_px = 1.5;               // std of the keypoints' 2D noise, pixels
  double drop = 0.03;                  // probability that a keypoint is missing
  uint64_t seed = 1;                   // of the noise, drops and confidences
  SynthCamera camera = SynthCamera::kWeak;
  // Perspective only:
  double focal_px = 0;  // 0 = from fov_deg
  double fov_deg = 60;  // horizontal field of view
  SynthPath path = SynthPath::kTowards;
  double near_m = 2, far_m = 8;  // nearest and farthest distance
  double camera_height_m = 1.5;  // above the floor

  bool Check(std::string* error) const;
};

// The pinhole camera at (0, height, 0) looking along -z, pitched down by
// the elevation; camera_from_world rows: right, down, forward.
struct PinholeScene {
  Eigen::Matrix3d camera_from_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d camera_in_world = Eigen::Vector3d::Zero();  // cm
  double focal_px = 0;
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();
  // Pixels and depth (cm) of world points (cm).
  Eigen::Vector2d Project(const Eigen::Vector3d& p_world, double* depth = nullptr) const;
};

constexpr int kBody25Keypoints = 25;

struct SynthFrame {
  JointPositions joints_in_world;                        // cm (perspective: on the path)
  Keypoints2D joints_in_image;                           // pixels
  Eigen::Matrix<double, 3, kNumJoints> figure_in_image;  // pixels and depth (weak: depth in pixels too), to draw
  double pixels_per_cm = 1;                              // at the waist (the limbs' thickness)
  // BODY_25 as a detector file holds them: x, y (pixels) and confidence,
  // rounded to 1e-3; a keypoint not detected is (0, 0, 0).
  std::array<Eigen::Vector3d, kBody25Keypoints> body25;
  std::array<bool, kBody25Keypoints> body25_detected{};
};

struct SynthScene {
  double fps = 30;
  SynthCamera camera = SynthCamera::kWeak;
  WeakPerspectiveCamera weak;  // SynthCamera::kWeak
  PinholeScene pinhole;        // SynthCamera::kPerspective
  std::vector<SynthFrame> frames;
};

// The scene of `poses` (world, cm; at least one) at `fps`, with the
// keypoints moved by `offsets` (zero: on the joints). Throws OptionError
// when the options fail Check().
SynthScene MakeSynthScene(const std::vector<JointPositions>& poses, double fps, const KeypointOffsets& offsets,
                          const SynthSceneOptions& options);

// truth_3d.csv: frame,time_s,joint,x,y,z,u,v, one row per frame and joint.
std::string SynthTruthCsv(const SynthScene& scene);

// One frame's OpenPose JSON file (one person, BODY_25), with its newline.
std::string SynthOpenPoseJson(const SynthFrame& frame);

// camera.json's camera and noise: the camera (weak: scale, rotation,
// translation; perspective: focal length, principal point, rotation,
// position, path), fps, frames, size, noise, drop probability, seed.
nlohmann::json SynthCameraJson(const SynthScene& scene, const SynthSceneOptions& options);

}  // namespace plcr
