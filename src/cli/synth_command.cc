// plcr synth: a sample clip with known ground truth, made from a CMU trial:
// a rendered video of the moving figure (video.mp4), its 2D keypoints as
// OpenPose BODY_25 JSON with noise and dropped joints (openpose/), and the
// ground-truth 3D joints and camera (truth_3d.csv, camera.json).
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "io/bvh.h"
#include "io/mapping_file.h"
#include "reconstruct/camera.h"
#include "util/error.h"
#include "util/file.h"
#include "video/render.h"
#include "video/video_io.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>

namespace plcr {
namespace {

struct SynthArgs {
  std::string bvh;
  std::string out;
  int start = 0;
  int frames = 150;
  int stride = 4;
  int width = 640, height = 480;
  double azimuth = 30, elevation = 8;
  double noise_px = 1.5;
  double drop = 0.03;
  uint64_t seed = 1;
  int crf = 23;
  std::string mapping = "auto";
  // perspective: a pinhole camera --camera-height-m above the floor (the
  // clip's y = 0), pitched down by --elevation, the figure on --path.
  std::string camera = "weak";
  double focal_px = 0;  // 0 = from --fov-deg
  double fov_deg = 60;
  std::string path = "towards";  // towards | across | none (perspective)
  double near_m = 2, far_m = 8;
  double camera_height_m = 1.5;
  bool Check(std::string* error) const;
};

bool SynthArgs::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (frames < 1 || frames > 1000000) return fail(fmt::format("--frames must be in [1, 1000000], got {}", frames));
  if (stride < 1) return fail(fmt::format("--stride must be >= 1, got {}", stride));
  if (start < 0) return fail(fmt::format("--start must be >= 0, got {}", start));
  // The encoder takes 1 to 16384 pixels a side; yuv420p wants them even.
  for (const auto& [name, value] : {std::pair<const char*, int>{"--width", width}, {"--height", height}})
    if (value < 16 || value > 16384 || (value & 1))
      return fail(fmt::format("{} must be even and in [16, 16384], got {}", name, value));
  if (!std::isfinite(azimuth) || !std::isfinite(elevation) || std::abs(elevation) >= 90)
    return fail(fmt::format("--azimuth must be finite and --elevation in (-90, 90), got {} and {}", azimuth, elevation));
  if (!(noise_px >= 0 && noise_px <= 1000)) return fail(fmt::format("--noise must be in [0, 1000] pixels, got {}", noise_px));
  if (!(drop >= 0 && drop <= 1)) return fail(fmt::format("--drop must be in [0, 1], got {}", drop));
  std::string why;
  if (!EncoderOptions{crf, "medium"}.Check(&why)) return fail("--crf: " + why);
  if (camera != "weak" && camera != "perspective") return fail("--camera: expected weak or perspective, got '" + camera + "'");
  if (path != "towards" && path != "across" && path != "none")
    return fail("--path: expected towards, across or none, got '" + path + "'");
  if (!(focal_px >= 0 && std::isfinite(focal_px))) return fail(fmt::format("--focal-px must be >= 0, got {}", focal_px));
  if (!(fov_deg > 1 && fov_deg < 179)) return fail(fmt::format("--fov-deg must be in (1, 179), got {}", fov_deg));
  if (!(near_m >= 0.5 && far_m >= near_m && far_m <= 1000))
    return fail(fmt::format("--near-m and --far-m: expected 0.5 <= near <= far <= 1000, got {} and {}", near_m, far_m));
  if (!(camera_height_m >= 0 && camera_height_m <= 100))
    return fail(fmt::format("--camera-height-m must be in [0, 100], got {}", camera_height_m));
  return true;
}

// The perspective scene: the camera at (0, height, 0) looking along -z,
// pitched down by `elevation`; camera_from_world rows: right, down, forward.
struct PinholeScene {
  Eigen::Matrix3d camera_from_world;
  Eigen::Vector3d camera_in_world;  // cm
  double focal_px;
  Eigen::Vector2d principal_point;
  // Pixels and depth (cm) of world points (cm).
  Eigen::Vector2d Project(const Eigen::Vector3d& p_world, double* depth = nullptr) const {
    const Eigen::Vector3d c = camera_from_world * (p_world - camera_in_world);
    if (depth) *depth = c.z();
    return focal_px * c.head<2>() / c.z() + principal_point;
  }
};

// The clip's poses put on the path of --path (perspective): the horizontal
// root motion removed, each pose turned so that the clip's travel direction
// (first to last waist; the first frame's facing when it moves less than
// 0.5 m) points along the path, then moved along it from --far-m to
// --near-m in front of the camera (towards) or from 2.5 m left to right at
// the middle distance (across); none keeps the clip's motion, centred at the
// middle distance. The vertical motion is kept.
std::vector<JointPositions> PlaceOnPath(const std::vector<JointPositions>& poses, const SynthArgs& a) {
  const Eigen::Vector3d first = poses.front().col(kWaist), last = poses.back().col(kWaist);
  Eigen::Vector2d travel(last.x() - first.x(), last.z() - first.z());
  if (travel.norm() < 50) {
    const Eigen::Vector3d hips = poses.front().col(kLHip) - poses.front().col(kRHip);
    travel = Eigen::Vector2d(-hips.z(), hips.x());  // the facing: +z when l_hip - r_hip is +x
  }
  const double mid = 0.5 * (a.near_m + a.far_m) * 100;
  Eigen::Vector2d direction(0, 1);  // towards the camera: +z
  if (a.path == "across") direction = Eigen::Vector2d(1, 0);
  const double turn = a.path == "none" ? 0.0 : std::atan2(direction.x(), direction.y()) - std::atan2(travel.x(), travel.y());
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(turn + a.azimuth * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const JointPositions& p : poses) centre += p.col(kWaist);
  centre /= static_cast<double>(poses.size());
  std::vector<JointPositions> out;
  const size_t n = poses.size();
  for (size_t f = 0; f < n; ++f) {
    const double t = n > 1 ? static_cast<double>(f) / static_cast<double>(n - 1) : 0.0;
    const Eigen::Vector3d waist = poses[f].col(kWaist);
    Eigen::Vector3d root;
    if (a.path == "towards") {
      root = Eigen::Vector3d(30, waist.y(), -(a.far_m * 100 + t * (a.near_m - a.far_m) * 100));
    } else if (a.path == "across") {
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

// What plcr synth writes into --out.
const char* const kSynthFiles[] = {"video.mp4", "truth_3d.csv", "camera.json"};

// Keypoint files of an earlier plcr synth run (synth_<12 digits>_keypoints.json).
bool IsSynthKeypointFile(const std::string& name) {
  const std::string prefix = "synth_", suffix = "_keypoints.json";
  return name.size() == prefix.size() + 12 + suffix.size() && name.rfind(prefix, 0) == 0 &&
         name.compare(prefix.size() + 12, suffix.size(), suffix) == 0 &&
         name.find_first_not_of("0123456789", prefix.size()) == prefix.size() + 12;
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
  k[0] = j.col(kHeadTop) + 6.0 * up.cross(left).normalized() * -1.0 + -3.0 * up;  // nose: in front, a little below the eyes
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
    auto shift = [&](int joint) -> Eigen::Vector3d { return canonical_from_world.transpose() * offsets.offset_in_model[joint]; };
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

int RunSynth(const SynthArgs& a) {
  namespace fs = std::filesystem;
  std::string why;
  if (!a.Check(&why)) throw OptionError("synth", why);
  const fs::path out(a.out), openpose = out / "openpose";
  for (const char* name : kSynthFiles)
    if (SamePath(a.bvh, (out / name).string()))
      throw OptionError("--bvh", fmt::format("{} is {}, an output plcr synth writes into --out {}: write into another folder",
                                             a.bvh, (out / name).string(), a.out));
  // A reused folder: its openpose/ is replaced as a whole, so it may hold only
  // the keypoint files of an earlier run (else two clips would mix).
  std::error_code ec;
  if (fs::exists(fs::symlink_status(openpose, ec))) {
    if (!fs::is_directory(fs::symlink_status(openpose, ec)))
      throw OutputError(openpose.string(), "exists and is not a folder; give another --out");
    for (const auto& e : fs::directory_iterator(openpose, ec))
      if (!IsSynthKeypointFile(e.path().filename().string()))
        throw OutputError(openpose.string(), fmt::format("holds {}, which plcr synth did not write; give another --out "
                                                         "or empty the folder",
                                                         e.path().filename().string()));
  }
  std::string mapping_path;
  const std::optional<KeypointOffsets> mapping = ResolveKeypointMapping(a.mapping, "body25", &mapping_path);
  const KeypointOffsets detector_offsets = mapping ? *mapping : KeypointOffsets();
  const MotionClip clip = LoadMotionClip(a.bvh);
  std::vector<JointPositions> poses;
  for (int f = a.start; f < static_cast<int>(clip.joints_in_world.size()) && static_cast<int>(poses.size()) < a.frames; f += a.stride)
    poses.push_back(clip.joints_in_world[f]);
  if (poses.empty()) throw OptionError("--start", fmt::format("is beyond the clip's {} frames", clip.joints_in_world.size()));
  const double fps = 1.0 / (clip.frame_time * a.stride);
  const bool perspective = a.camera == "perspective";
  if (perspective) poses = PlaceOnPath(poses, a);
  PinholeScene scene;
  if (perspective) {
    const double pitch = a.elevation * M_PI / 180;
    const Eigen::Vector3d forward(0, -std::sin(pitch), -std::cos(pitch));
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized();
    scene.camera_from_world.row(0) = right;
    scene.camera_from_world.row(1) = forward.cross(right);
    scene.camera_from_world.row(2) = forward;
    scene.camera_in_world = Eigen::Vector3d(0, a.camera_height_m * 100, 0);
    scene.focal_px = a.focal_px > 0 ? a.focal_px : 0.5 * a.width / std::tan(0.5 * a.fov_deg * M_PI / 180);
    scene.principal_point = Eigen::Vector2d(a.width / 2.0, a.height / 2.0);
  }

  // A fixed camera looking at the figure; scale and centre fit its motion to 70% of the height.
  const double az = a.azimuth * M_PI / 180, el = a.elevation * M_PI / 180;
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
  // Pixels of a world point (cm), and its depth along the camera's axis (cm).
  auto project = [&](const Eigen::Vector3d& p, double* depth) -> Eigen::Vector2d {
    if (perspective) return scene.Project(p, depth);
    *depth = camera.rotation.row(2).dot(p);
    return camera.Projection() * p + camera.translation;
  };

  // Everything goes to temporary names (openpose.part-<pid>/, video.mp4's
  // .part) and into place at the end; a failure removes what this run made.
  CreateOutputFolder(a.out);
  const FolderLock lock(a.out);
  const fs::path openpose_part = PartPath(openpose.string());
  fs::remove_all(openpose_part, ec);
  auto writer = VideoWriter::Open((out / "video.mp4").string(), a.width, a.height, fps, EncoderOptions{a.crf, "medium"});
  std::vector<std::string> committed;  // this run's files already in place
  struct Rollback {
    std::function<void()> undo;
    ~Rollback() {
      if (undo) undo();
    }
  } rollback{[&] {
    writer->Discard();
    std::error_code ignored;
    fs::remove_all(openpose_part, ignored);
    for (const std::string& path : committed) fs::remove(path, ignored);
  }};
  fs::create_directories(openpose_part, ec);
  if (!fs::is_directory(openpose_part)) throw OutputError(openpose_part.string(), "cannot create this folder: " + ec.message());
  std::mt19937_64 rng(a.seed);
  std::normal_distribution<double> noise(0.0, a.noise_px);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::string truth = "frame,time_s,joint,x,y,z,u,v\n";
  Image image(a.width, a.height);
  for (size_t f = 0; f < poses.size(); ++f) {
    const JointPositions& p = poses[f];
    Keypoints2D uv;
    Eigen::Matrix<double, 3, kNumJoints> in_image;
    for (int l = 0; l < kNumJoints; ++l) {
      double depth = 0;
      uv.col(l) = project(p.col(l), &depth);
      in_image.col(l) << uv.col(l), depth;
    }
    // Pixels per cm at the waist (the limbs' thickness).
    const double pixels_per_cm = perspective ? scene.focal_px / std::max(in_image(2, kWaist), 1.0) : camera.scale;
    if (!perspective) in_image.row(2) *= camera.scale;
    RenderFigure(in_image, pixels_per_cm, &image);
    writer->Write(image);
    for (int l = 0; l < kNumJoints; ++l)
      truth += fmt::format("{},{:.4f},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f}\n", f, f / fps, JointName(l), p(0, l), p(1, l),
                           p(2, l), uv(0, l), uv(1, l));
    std::array<bool, 25> present;
    const auto keypoints = Body25(p, detector_offsets, &present);
    nlohmann::json flat = nlohmann::json::array();
    for (int k = 0; k < 25; ++k) {
      if (!present[k] || unit(rng) < a.drop) {
        flat.insert(flat.end(), {0, 0, 0});
        continue;
      }
      double depth = 0;
      const Eigen::Vector2d q = project(keypoints[k], &depth);
      flat.insert(flat.end(), {std::round((q.x() + noise(rng)) * 1000) / 1000, std::round((q.y() + noise(rng)) * 1000) / 1000,
                               std::round((0.6 + 0.35 * unit(rng)) * 1000) / 1000});
    }
    nlohmann::json person = {{"person_id", {-1}}, {"pose_keypoints_2d", flat}, {"face_keypoints_2d", nlohmann::json::array()},
                             {"hand_left_keypoints_2d", nlohmann::json::array()}, {"hand_right_keypoints_2d", nlohmann::json::array()}};
    nlohmann::json frame = {{"version", 1.3}, {"people", {person}}};
    WriteFileAtomically((openpose_part / fmt::format("synth_{:012d}_keypoints.json", f)).string(), frame.dump() + "\n");
  }
  WriteFileAtomically((out / "truth_3d.csv").string(), truth);
  committed.push_back((out / "truth_3d.csv").string());
  auto rows = [](const Eigen::Matrix3d& r) {
    return nlohmann::json{{r(0, 0), r(0, 1), r(0, 2)}, {r(1, 0), r(1, 1), r(1, 2)}, {r(2, 0), r(2, 1), r(2, 2)}};
  };
  nlohmann::json cam =
      perspective ? nlohmann::json{{"camera", "perspective"},
                                   {"focal_px", scene.focal_px},
                                   {"principal_point_px", {scene.principal_point.x(), scene.principal_point.y()}},
                                   {"rotation_camera_from_world", rows(scene.camera_from_world)},
                                   {"camera_in_world_cm", {0, a.camera_height_m * 100, 0}},
                                   {"world", "the clip's: y up, the floor at y = 0, cm; the camera looks along -z"},
                                   {"path", a.path}, {"near_m", a.near_m}, {"far_m", a.far_m}}
                  : nlohmann::json{{"camera", "weak"},
                                   {"scale_px_per_cm", camera.scale},
                                   {"rotation_camera_from_world", rows(camera.rotation)},
                                   {"translation_px", {camera.translation.x(), camera.translation.y()}}};
  cam.update(nlohmann::json{
                        {"fps", fps}, {"frames", poses.size()}, {"width", a.width}, {"height", a.height},
                        {"keypoint_mapping", mapping_path.empty() ? std::string("none") : fs::path(mapping_path).filename().string()},
                        {"source", {{"bvh", fs::path(a.bvh).filename().string()}, {"rig", clip.rig}, {"start_frame", a.start}, {"stride", a.stride}}},
                        {"noise_px", a.noise_px}, {"drop_probability", a.drop}, {"seed", a.seed},
                        {"command", fmt::format("plcr synth --bvh {} --start {} --frames {} --stride {} --width {} --height {} "
                                                "--azimuth {} --elevation {} --noise {} --drop {} --seed {} --out {}",
                                                fs::path(a.bvh).filename().string(), a.start, a.frames, a.stride, a.width, a.height,
                                                a.azimuth, a.elevation, a.noise_px, a.drop, a.seed, a.out) +
                                        (perspective ? fmt::format(" --camera perspective --focal-px {} --path {} --near-m {} "
                                                                   "--far-m {} --camera-height-m {}",
                                                                   scene.focal_px, a.path, a.near_m, a.far_m, a.camera_height_m)
                                                     : std::string())}});
  WriteFileAtomically((out / "camera.json").string(), cam.dump(2) + "\n");
  committed.push_back((out / "camera.json").string());
  writer->Close();
  committed.push_back((out / "video.mp4").string());
  // The earlier run's keypoints (only those: checked above) make way for this run's.
  fs::remove_all(openpose, ec);
  if (ec) throw OutputError(openpose.string(), "cannot remove the keypoints of an earlier run: " + ec.message());
  fs::rename(openpose_part, openpose, ec);
  if (ec) throw OutputError(openpose.string(), "cannot rename " + openpose_part.string() + " to it: " + ec.message());
  rollback.undo = nullptr;
  std::printf("synth: %zu frames at %.1f fps from %s -> %s (video.mp4, openpose/, truth_3d.csv, camera.json)\n", poses.size(), fps,
              a.bvh.c_str(), a.out.c_str());
  return kExitOk;
}

}  // namespace

CommandRunner AddSynthCommand(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  app.add_option("--bvh", a->bvh, "motion capture trial (BVH) to animate")->required();
  app.add_option("--out,-o", a->out, "output folder")->required();
  app.add_option("--start", a->start, "first frame (of the file's frames, after the T-pose)")->capture_default_str();
  app.add_option("--frames", a->frames, "frames to make")->capture_default_str();
  app.add_option("--stride", a->stride, "keep every N-th frame (120 fps data: 4 = 30 fps)")->capture_default_str();
  app.add_option("--width", a->width, "video width (even)")->capture_default_str();
  app.add_option("--height", a->height, "video height (even)")->capture_default_str();
  app.add_option("--azimuth", a->azimuth, "camera azimuth, degrees")->capture_default_str();
  app.add_option("--elevation", a->elevation, "camera elevation, degrees")->capture_default_str();
  app.add_option("--noise", a->noise_px, "2D keypoint noise std, pixels")->capture_default_str();
  app.add_option("--drop", a->drop, "probability that a keypoint is missing (0,0,0)")->capture_default_str();
  app.add_option("--seed", a->seed, "seed of the noise")->capture_default_str();
  app.add_option("--crf", a->crf, "x264 CRF of video.mp4")->capture_default_str();
  app.add_option("--mapping", a->mapping,
                 "where the BODY_25 keypoints sit: auto (as a detector puts them: the bundled "
                 "models/mapping-body25.json, which plcr video then undoes), none (on the joints), or a mapping file")
      ->capture_default_str();
  app.add_option("--camera", a->camera,
                 "weak: a weak-perspective camera fitted to the motion; perspective: a pinhole camera in a room, "
                 "the figure on --path")->capture_default_str();
  app.add_option("--focal-px", a->focal_px, "perspective: focal length, pixels (0 = from --fov-deg)")->capture_default_str();
  app.add_option("--fov-deg", a->fov_deg, "perspective: horizontal field of view, degrees")->capture_default_str();
  app.add_option("--path", a->path,
                 "perspective: towards (from --far-m to --near-m, 0.3 m right of the axis), across (5 m left to right at "
                 "the middle distance) or none (the clip's own motion at the middle distance)")->capture_default_str();
  app.add_option("--near-m", a->near_m, "perspective: nearest distance, metres")->capture_default_str();
  app.add_option("--far-m", a->far_m, "perspective: farthest distance, metres")->capture_default_str();
  app.add_option("--camera-height-m", a->camera_height_m, "perspective: camera height above the floor, metres (--elevation pitches it down)")
      ->capture_default_str();
  return [a] { return RunSynth(*a); };
}

}  // namespace plcr
