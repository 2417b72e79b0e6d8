#include "io/synth_scene.h"

#include "util/error.h"

#include <numbers>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace plcr {

const char* SynthCameraName(SynthCamera camera) { return camera == SynthCamera::kPerspective ? "perspective" : "weak"; }

std::optional<SynthCamera> SynthCameraFromName(const std::string& name) {
  for (SynthCamera c : {SynthCamera::kWeak, SynthCamera::kPerspective})
    if (name == SynthCameraName(c)) return c;
  return std::nullopt;
}

const char* SynthPathName(SynthPath path) {
  switch (path) {
    case SynthPath::kTowards: return "towards";
    case SynthPath::kAcross: return "across";
    case SynthPath::kNone: return "none";
  }
  return "?";
}

std::optional<SynthPath> SynthPathFromName(const std::string& name) {
  for (SynthPath p : {SynthPath::kTowards, SynthPath::kAcross, SynthPath::kNone})
    if (name == SynthPathName(p)) return p;
  return std::nullopt;
}

bool SynthSceneOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  for (const auto& [name, value] : {std::pair<const char*, int>{"width", width}, {"height", height}})
    if (value < 16 || value > 16384 || (value & 1))
      return fail(fmt::format("{} must be even and in [16, 16384], got {}", name, value));
  if (!std::isfinite(azimuth) || !std::isfinite(elevation) || std::abs(elevation) >= 90)
    return fail(fmt::format("azimuth must be finite and elevation in (-90, 90), got {} and {}", azimuth, elevation));
  if (!(noise_px >= 0 && noise_px <= 1000)) return fail(fmt::format("noise_px must be in [0, 1000], got {}", noise_px));
  if (!(drop >= 0 && drop <= 1)) return fail(fmt::format("drop must be in [0, 1], got {}", drop));
  if (camera != SynthCamera::kWeak && camera != SynthCamera::kPerspective)
    return fail(fmt::format("camera must be weak or perspective, got {}", static_cast<int>(camera)));
  if (path != SynthPath::kTowards && path != SynthPath::kAcross && path != SynthPath::kNone)
    return fail(fmt::format("path must be towards, across or none, got {}", static_cast<int>(path)));
  if (!(focal_px >= 0 && std::isfinite(focal_px))) return fail(fmt::format("focal_px must be >= 0, got {}", focal_px));
  if (!(fov_deg > 1 && fov_deg < 179)) return fail(fmt::format("fov_deg must be in (1, 179), got {}", fov_deg));
  if (!(near_m >= 0.5 && far_m >= near_m && far_m <= 1000))
    return fail(fmt::format("near_m and far_m: expected 0.5 <= near <= far <= 1000, got {} and {}", near_m, far_m));
  if (!(camera_height_m >= 0 && camera_height_m <= 100))
    return fail(fmt::format("camera_height_m must be in [0, 100], got {}", camera_height_m));
  return true;
}

Eigen::Vector2d PinholeScene::Project(const Eigen::Vector3d& p_world, double* depth) const {
  const Eigen::Vector3d c = camera_from_world * (p_world - camera_in_world);
  if (depth) *depth = c.z();
  return focal_px * c.head<2>() / c.z() + principal_point;
}

namespace {

// The clip's poses put on the path (perspective): the horizontal root
// motion removed, each pose turned so that the clip's travel direction
// (first to last waist; the first frame's facing when it moves less than
// 0.5 m) points along the path, then moved along it from far_m to near_m in
// front of the camera (towards) or from 2.5 m left to right at the middle
// distance (across); none keeps the clip's motion, centred at the middle
// distance. The vertical motion is kept.
std::vector<JointPositions> PlaceOnPath(const std::vector<JointPositions>& poses, const SynthSceneOptions& a) {
  const Eigen::Vector3d first = poses.front().col(kWaist), last = poses.back().col(kWaist);
  Eigen::Vector2d travel(last.x() - first.x(), last.z() - first.z());
  if (travel.norm() < 50) {
    const Eigen::Vector3d hips = poses.front().col(kLHip) - poses.front().col(kRHip);
    travel = Eigen::Vector2d(-hips.z(), hips.x());  // the facing: +z when l_hip - r_hip is +x
  }
  const double mid = 0.5 * (a.near_m + a.far_m) * 100;
  Eigen::Vector2d direction(0, 1);  // towards the camera: +z
  if (a.path == SynthPath::kAcross) direction = Eigen::Vector2d(1, 0);
  const double turn =
      a.path == SynthPath::kNone ? 0.0 : std::atan2(direction.x(), direction.y()) - std::atan2(travel.x(), travel.y());
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(turn + a.azimuth * std::numbers::pi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const JointPositions& p : poses) centre += p.col(kWaist);
  centre /= static_cast<double>(poses.size());
  std::vector<JointPositions> out;
  const size_t n = poses.size();
  for (size_t f = 0; f < n; ++f) {
    const double t = n > 1 ? static_cast<double>(f) / static_cast<double>(n - 1) : 0.0;
    const Eigen::Vector3d waist = poses[f].col(kWaist);
    Eigen::Vector3d root;
    if (a.path == SynthPath::kTowards) {
      root = Eigen::Vector3d(30, waist.y(), -(a.far_m * 100 + t * (a.near_m - a.far_m) * 100));
    } else if (a.path == SynthPath::kAcross) {
      root = Eigen::Vector3d(-250 + 500 * t, waist.y(), -mid);
    } else {
      root = rotation * (waist - Eigen::Vector3d(centre.x(), 0, centre.z())) + Eigen::Vector3d(0, 0, -mid);
      root.y() = waist.y();
    }
    JointPositions p;
    for (int l = 0; l < kNumJoints; ++l) p.col(l) = root + rotation * (poses[f].col(l) - waist);
    out.push_back(p);
  }
  return out;
}

PinholeScene MakePinhole(const SynthSceneOptions& a) {
  PinholeScene scene;
  const double pitch = a.elevation * std::numbers::pi / 180;
  const Eigen::Vector3d forward(0, -std::sin(pitch), -std::cos(pitch));
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized();
  scene.camera_from_world.row(0) = right;
  scene.camera_from_world.row(1) = forward.cross(right);
  scene.camera_from_world.row(2) = forward;
  scene.camera_in_world = Eigen::Vector3d(0, a.camera_height_m * 100, 0);
  scene.focal_px = a.focal_px > 0 ? a.focal_px : 0.5 * a.width / std::tan(0.5 * a.fov_deg * std::numbers::pi / 180);
  scene.principal_point = Eigen::Vector2d(a.width / 2.0, a.height / 2.0);
  return scene;
}

// A fixed camera looking at the figure; scale and centre fit its motion to
// 70% of the height (and at most 80% of the width).
WeakPerspectiveCamera FitWeakCamera(const std::vector<JointPositions>& poses, const SynthSceneOptions& a) {
  const double az = a.azimuth * std::numbers::pi / 180, el = a.elevation * std::numbers::pi / 180;
  const Eigen::Vector3d towards(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  const Eigen::Vector3d forward = -towards;
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  WeakPerspectiveCamera camera;
  camera.rotation.row(0) = right;
  camera.rotation.row(1) = down;
  camera.rotation.row(2) = forward;
  camera.scale = 1;
  camera.translation.setZero();
  Eigen::AlignedBox2d box;
  for (const JointPositions& p : poses)
    for (int l = 0; l < kNumJoints; ++l) box.extend(camera.Project(p).col(l));
  camera.scale = 0.7 * a.height / std::max(box.sizes().y(), 1e-9);
  camera.scale = std::min(camera.scale, 0.8 * a.width / std::max(box.sizes().x(), 1e-9));
  camera.translation = Eigen::Vector2d(a.width / 2.0, a.height / 2.0) - camera.scale * box.center();
  return camera;
}

// Pixels of a world point (cm), and its depth along the camera's axis (cm).
Eigen::Vector2d ProjectInScene(const SynthScene& scene, const Eigen::Vector3d& p, double* depth) {
  if (scene.camera == SynthCamera::kPerspective) return scene.pinhole.Project(p, depth);
  *depth = scene.weak.rotation.row(2).dot(p);
  return scene.weak.Projection() * p + scene.weak.translation;
}

// BODY_25 keypoints of a pose (world, cm): the 18 joints plus eyes, ears and
// nose placed on the head, so that the layout table gives back the joints;
// then the torso and head keypoints moved where a detector puts them (the
// offsets of a keypoint mapping, in the pose's canonical frame; none: where
// the joints are). Feet are left missing.
std::array<Eigen::Vector3d, 25> Body25(const JointPositions& j, const KeypointOffsets& offsets,
                                       std::array<bool, 25>* present) {
  std::array<Eigen::Vector3d, 25> k;
  present->fill(true);
  const Eigen::Vector3d left = (j.col(kLShoulder) - j.col(kRShoulder)).normalized();
  const Eigen::Vector3d up = (j.col(kHeadTop) - j.col(kHead)).normalized();
  k[0] = j.col(kHeadTop) + 6.0 * up.cross(left).normalized() * -1.0 +
         -3.0 * up;  // nose: in front, a little below the eyes
  k[1] = j.col(kNeck);
  k[2] = j.col(kRShoulder);
  k[3] = j.col(kRElbow);
  k[4] = j.col(kRWrist);
  k[5] = j.col(kLShoulder);
  k[6] = j.col(kLElbow);
  k[7] = j.col(kLWrist);
  k[8] = j.col(kWaist);
  k[9] = j.col(kRHip);
  k[10] = j.col(kRKnee);
  k[11] = j.col(kRAnkle);
  k[12] = j.col(kLHip);
  k[13] = j.col(kLKnee);
  k[14] = j.col(kLAnkle);
  k[15] = j.col(kHeadTop) - 3.2 * left;
  k[16] = j.col(kHeadTop) + 3.2 * left;
  k[17] = j.col(kHead) - 7.5 * left;
  k[18] = j.col(kHead) + 7.5 * left;
  for (int i = 19; i < 25; ++i) {
    k[i].setZero();
    (*present)[i] = false;
  }
  if (!offsets.IsZero()) {
    Eigen::Matrix3d canonical_from_world;
    ToCanonicalFrame(j, &canonical_from_world);
    auto shift = [&](int joint) -> Eigen::Vector3d {
      return canonical_from_world.transpose() * offsets.offset_in_model[joint];
    };
    k[8] += shift(kWaist);
    k[1] += shift(kNeck);
    k[17] += shift(kHead);
    k[18] += shift(kHead);
    k[15] += shift(kHeadTop);
    k[16] += shift(kHeadTop);
    k[2] += shift(kRShoulder);
    k[5] += shift(kLShoulder);
    k[9] += shift(kRHip);
    k[12] += shift(kLHip);
  }
  return k;
}

// One frame: the joints in the image, the figure to draw, and the keypoints
// as a detector gives them (drops, noise and confidences drawn from rng in
// keypoint order: drop, x noise, y noise, confidence).
SynthFrame MakeFrame(const SynthScene& scene, const JointPositions& p, const KeypointOffsets& offsets,
                     const SynthSceneOptions& a, std::mt19937_64& rng, std::normal_distribution<double>& noise,
                     std::uniform_real_distribution<double>& unit) {
  const bool perspective = scene.camera == SynthCamera::kPerspective;
  SynthFrame frame;
  frame.joints_in_world = p;
  Keypoints2D& uv = frame.joints_in_image;
  Eigen::Matrix<double, 3, kNumJoints>& in_image = frame.figure_in_image;
  for (int l = 0; l < kNumJoints; ++l) {
    double depth = 0;
    uv.col(l) = ProjectInScene(scene, p.col(l), &depth);
    in_image.col(l) << uv.col(l), depth;
  }
  // Pixels per cm at the waist (the limbs' thickness).
  frame.pixels_per_cm = perspective ? scene.pinhole.focal_px / std::max(in_image(2, kWaist), 1.0) : scene.weak.scale;
  if (!perspective) in_image.row(2) *= scene.weak.scale;
  std::array<bool, 25> present;
  const auto keypoints = Body25(p, offsets, &present);
  for (int k = 0; k < kBody25Keypoints; ++k) {
    if (!present[k] || unit(rng) < a.drop) {
      frame.body25[k].setZero();
      frame.body25_detected[k] = false;
      continue;
    }
    double depth = 0;
    const Eigen::Vector2d q = ProjectInScene(scene, keypoints[k], &depth);
    const double x = std::round((q.x() + noise(rng)) * 1000) / 1000;
    const double y = std::round((q.y() + noise(rng)) * 1000) / 1000;
    const double confidence = std::round((0.6 + 0.35 * unit(rng)) * 1000) / 1000;
    frame.body25[k] = Eigen::Vector3d(x, y, confidence);
    frame.body25_detected[k] = true;
  }
  return frame;
}

}  // namespace

SynthScene MakeSynthScene(const std::vector<JointPositions>& clip_poses, double fps, const KeypointOffsets& offsets,
                          const SynthSceneOptions& a) {
  std::string why;
  if (!a.Check(&why)) throw OptionError("synth scene", why);
  if (clip_poses.empty()) throw OptionError("synth scene", "no poses");
  SynthScene scene;
  scene.fps = fps;
  scene.camera = a.camera;
  const bool perspective = a.camera == SynthCamera::kPerspective;
  const std::vector<JointPositions> poses = perspective ? PlaceOnPath(clip_poses, a) : clip_poses;
  if (perspective) scene.pinhole = MakePinhole(a);
  scene.weak = FitWeakCamera(poses, a);
  std::mt19937_64 rng(a.seed);
  std::normal_distribution<double> noise(0.0, a.noise_px);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const JointPositions& p : poses) scene.frames.push_back(MakeFrame(scene, p, offsets, a, rng, noise, unit));
  return scene;
}

std::string SynthTruthCsv(const SynthScene& scene) {
  std::string truth = "frame,time_s,joint,x,y,z,u,v\n";
  for (size_t f = 0; f < scene.frames.size(); ++f) {
    const JointPositions& p = scene.frames[f].joints_in_world;
    const Keypoints2D& uv = scene.frames[f].joints_in_image;
    for (int l = 0; l < kNumJoints; ++l)
      truth += fmt::format("{},{:.4f},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f}\n", f, f / scene.fps, JointName(l), p(0, l),
                           p(1, l), p(2, l), uv(0, l), uv(1, l));
  }
  return truth;
}

std::string SynthOpenPoseJson(const SynthFrame& frame) {
  nlohmann::json flat = nlohmann::json::array();
  for (int k = 0; k < kBody25Keypoints; ++k) {
    if (!frame.body25_detected[k]) {
      flat.insert(flat.end(), {0, 0, 0});
      continue;
    }
    const Eigen::Vector3d& v = frame.body25[k];
    flat.insert(flat.end(), {v.x(), v.y(), v.z()});
  }
  nlohmann::json person = {{"person_id", {-1}},
                           {"pose_keypoints_2d", flat},
                           {"face_keypoints_2d", nlohmann::json::array()},
                           {"hand_left_keypoints_2d", nlohmann::json::array()},
                           {"hand_right_keypoints_2d", nlohmann::json::array()}};
  nlohmann::json json = {{"version", 1.3}, {"people", {person}}};
  return json.dump() + "\n";
}

nlohmann::json SynthCameraJson(const SynthScene& scene, const SynthSceneOptions& a) {
  auto rows = [](const Eigen::Matrix3d& r) {
    return nlohmann::json{{r(0, 0), r(0, 1), r(0, 2)}, {r(1, 0), r(1, 1), r(1, 2)}, {r(2, 0), r(2, 1), r(2, 2)}};
  };
  const PinholeScene& pinhole = scene.pinhole;
  const WeakPerspectiveCamera& camera = scene.weak;
  nlohmann::json cam =
      scene.camera == SynthCamera::kPerspective
          ? nlohmann::json{{"camera", "perspective"},
                           {"focal_px", pinhole.focal_px},
                           {"principal_point_px", {pinhole.principal_point.x(), pinhole.principal_point.y()}},
                           {"rotation_camera_from_world", rows(pinhole.camera_from_world)},
                           {"camera_in_world_cm", {0, a.camera_height_m * 100, 0}},
                           {"world", "the clip's: y up, the floor at y = 0, cm; the camera looks along -z"},
                           {"path", SynthPathName(a.path)},
                           {"near_m", a.near_m},
                           {"far_m", a.far_m}}
          : nlohmann::json{{"camera", "weak"},
                           {"scale_px_per_cm", camera.scale},
                           {"rotation_camera_from_world", rows(camera.rotation)},
                           {"translation_px", {camera.translation.x(), camera.translation.y()}}};
  cam.update(nlohmann::json{{"fps", scene.fps},
                            {"frames", scene.frames.size()},
                            {"width", a.width},
                            {"height", a.height},
                            {"noise_px", a.noise_px},
                            {"drop_probability", a.drop},
                            {"seed", a.seed}});
  return cam;
}

}  // namespace plcr
