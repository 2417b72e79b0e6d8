// plcr synth: a sample clip with known ground truth, made from a CMU trial:
// a rendered video of the moving figure (video.mp4), its 2D keypoints as
// OpenPose BODY_25 JSON with noise and dropped joints (openpose/), and the
// ground-truth 3D joints and camera (truth_3d.csv, camera.json). The scene is
// io/synth_scene.h's; this file checks the flags and the output folder, draws
// the figure and writes the files.
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "io/bvh.h"
#include "io/mapping_file.h"
#include "io/synth_scene.h"
#include "util/error.h"
#include "util/file.h"
#include "video/render.h"
#include "video/video_io.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace plcr {
namespace {

struct SynthArgs {
  std::string bvh;
  std::string out;
  int start = 0;
  int frames = 150;
  int stride = 4;
  int crf = 23;
  std::string mapping = "auto";
  // perspective: a pinhole camera --camera-height-m above the floor (the
  // clip's y = 0), pitched down by --elevation, the figure on --path.
  std::string camera = "weak";
  std::string path = "towards";  // towards | across | none (perspective)
  SynthSceneOptions scene;       // camera and path from the two above
  bool Check(std::string* error) const;
  // The scene options with --camera and --path (after Check).
  SynthSceneOptions Scene() const;
};

bool SynthArgs::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  const SynthSceneOptions& o = scene;
  if (stride < 1) return fail(fmt::format("--stride must be >= 1, got {}", stride));
  if (start < 0) return fail(fmt::format("--start must be >= 0, got {}", start));
  // The encoder takes 1 to 16384 pixels a side; yuv420p wants them even.
  for (const auto& [name, value] : {std::pair<const char*, int>{"--width", o.width}, {"--height", o.height}})
    if (value < 16 || value > 16384 || (value & 1))
      return fail(fmt::format("{} must be even and in [16, 16384], got {}", name, value));
  if (!std::isfinite(o.azimuth) || !std::isfinite(o.elevation) || std::abs(o.elevation) >= 90)
    return fail(
        fmt::format("--azimuth must be finite and --elevation in (-90, 90), got {} and {}", o.azimuth, o.elevation));
  if (!(o.noise_px >= 0 && o.noise_px <= 1000))
    return fail(fmt::format("--noise must be in [0, 1000] pixels, got {}", o.noise_px));
  if (!(o.drop >= 0 && o.drop <= 1)) return fail(fmt::format("--drop must be in [0, 1], got {}", o.drop));
  std::string why;
  if (!EncoderOptions{crf, "medium"}.Check(&why)) return fail("--crf: " + why);
  if (!(o.focal_px >= 0 && std::isfinite(o.focal_px)))
    return fail(fmt::format("--focal-px must be >= 0, got {}", o.focal_px));
  if (!(o.fov_deg > 1 && o.fov_deg < 179)) return fail(fmt::format("--fov-deg must be in (1, 179), got {}", o.fov_deg));
  if (!(o.near_m >= 0.5 && o.far_m >= o.near_m && o.far_m <= 1000))
    return fail(
        fmt::format("--near-m and --far-m: expected 0.5 <= near <= far <= 1000, got {} and {}", o.near_m, o.far_m));
  if (!(o.camera_height_m >= 0 && o.camera_height_m <= 100))
    return fail(fmt::format("--camera-height-m must be in [0, 100], got {}", o.camera_height_m));
  return scene.Check(error);
}

SynthSceneOptions SynthArgs::Scene() const {
  SynthSceneOptions o = scene;
  o.camera = *SynthCameraFromName(camera);
  o.path = *SynthPathFromName(path);
  return o;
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

// --out may be reused, but not over the --bvh, and its openpose/ (replaced as
// a whole) may hold only the keypoint files of an earlier run (else two
// clips would mix).
void CheckSynthOutputs(const SynthArgs& a) {
  namespace fs = std::filesystem;
  const fs::path out(a.out), openpose = out / "openpose";
  for (const char* name : kSynthFiles)
    if (SamePath(a.bvh, (out / name).string()))
      throw OptionError(
          "--bvh", fmt::format("{} is {}, an output plcr synth writes into --out {}: write into another folder", a.bvh,
                               (out / name).string(), a.out));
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
}

// The clip's frames from --start, every --stride-th, at most --frames.
std::vector<JointPositions> SelectFrames(const MotionClip& clip, const SynthArgs& a) {
  std::vector<JointPositions> poses;
  for (int f = a.start; f < static_cast<int>(clip.joints_in_world.size()) && static_cast<int>(poses.size()) < a.frames;
       f += a.stride)
    poses.push_back(clip.joints_in_world[f]);
  if (poses.empty())
    throw OptionError("--start", fmt::format("is beyond the clip's {} frames", clip.joints_in_world.size()));
  return poses;
}

// camera.json: the scene's camera and noise, the mapping, the source and the command.
nlohmann::json CameraJson(const SynthScene& scene, const SynthArgs& a, const SynthSceneOptions& o,
                          const std::string& mapping_path, const std::string& rig) {
  namespace fs = std::filesystem;
  const bool perspective = o.camera == SynthCamera::kPerspective;
  nlohmann::json cam = SynthCameraJson(scene, o);
  cam.update(nlohmann::json{
      {"keypoint_mapping", mapping_path.empty() ? std::string("none") : fs::path(mapping_path).filename().string()},
      {"source",
       {{"bvh", fs::path(a.bvh).filename().string()}, {"rig", rig}, {"start_frame", a.start}, {"stride", a.stride}}},
      {"command", fmt::format("plcr synth --bvh {} --start {} --frames {} --stride {} --width {} --height {} "
                              "--azimuth {} --elevation {} --noise {} --drop {} --seed {} --out {}",
                              fs::path(a.bvh).filename().string(), a.start, a.frames, a.stride, o.width, o.height,
                              o.azimuth, o.elevation, o.noise_px, o.drop, o.seed, a.out) +
                      (perspective ? fmt::format(" --camera perspective --focal-px {} --path {} --near-m {} "
                                                 "--far-m {} --camera-height-m {}",
                                                 scene.pinhole.focal_px, a.path, o.near_m, o.far_m, o.camera_height_m)
                                   : std::string())}});
  return cam;
}

// The video, the keypoint files, truth_3d.csv and camera.json. Everything
// goes to temporary names (openpose.part-<pid>/, video.mp4's .part) and into
// place at the end; a failure removes what this run made.
void WriteSynthOutputs(const SynthArgs& a, const SynthScene& scene, const nlohmann::json& camera_json) {
  namespace fs = std::filesystem;
  const fs::path out(a.out), openpose = out / "openpose";
  const SynthSceneOptions& o = a.scene;
  std::error_code ec;
  CreateOutputFolder(a.out);
  const FolderLock lock(a.out);
  const fs::path openpose_part = PartPath(openpose.string());
  fs::remove_all(openpose_part, ec);
  auto writer =
      VideoWriter::Open((out / "video.mp4").string(), o.width, o.height, scene.fps, EncoderOptions{a.crf, "medium"});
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
  if (!fs::is_directory(openpose_part))
    throw OutputError(openpose_part.string(), "cannot create this folder: " + ec.message());
  Image image(o.width, o.height);
  for (size_t f = 0; f < scene.frames.size(); ++f) {
    const SynthFrame& frame = scene.frames[f];
    RenderFigure(frame.figure_in_image, frame.pixels_per_cm, &image);
    writer->Write(image);
    WriteFileAtomically((openpose_part / fmt::format("synth_{:012d}_keypoints.json", f)).string(),
                        SynthOpenPoseJson(frame));
  }
  WriteFileAtomically((out / "truth_3d.csv").string(), SynthTruthCsv(scene));
  committed.push_back((out / "truth_3d.csv").string());
  WriteFileAtomically((out / "camera.json").string(), camera_json.dump(2) + "\n");
  committed.push_back((out / "camera.json").string());
  writer->Close();
  committed.push_back((out / "video.mp4").string());
  // The earlier run's keypoints (only those: checked before) make way for this run's.
  fs::remove_all(openpose, ec);
  if (ec) throw OutputError(openpose.string(), "cannot remove the keypoints of an earlier run: " + ec.message());
  fs::rename(openpose_part, openpose, ec);
  if (ec) throw OutputError(openpose.string(), "cannot rename " + openpose_part.string() + " to it: " + ec.message());
  rollback.undo = nullptr;
}

int RunSynth(const SynthArgs& a) {
  std::string why;
  if (!a.Check(&why)) throw OptionError("synth", why);
  CheckSynthOutputs(a);
  std::string mapping_path;
  const std::optional<KeypointOffsets> mapping = ResolveKeypointMapping(a.mapping, "body25", &mapping_path);
  const MotionClip clip = LoadMotionClip(a.bvh);
  const std::vector<JointPositions> poses = SelectFrames(clip, a);
  const double fps = 1.0 / (clip.frame_time * a.stride);
  const SynthSceneOptions options = a.Scene();
  const SynthScene scene = MakeSynthScene(poses, fps, mapping ? *mapping : KeypointOffsets(), options);
  WriteSynthOutputs(a, scene, CameraJson(scene, a, options, mapping_path, clip.rig));
  std::printf("synth: %zu frames at %.1f fps from %s -> %s (video.mp4, openpose/, truth_3d.csv, camera.json)\n",
              poses.size(), fps, a.bvh.c_str(), a.out.c_str());
  return kExitOk;
}

}  // namespace

CommandRunner AddSynthCommand(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  app.add_option("--bvh", a->bvh, "motion capture trial (BVH) to animate")->required();
  app.add_option("--out,-o", a->out, "output folder")->required();
  app.add_option("--start", a->start, "first frame (of the file's frames, after the T-pose)")->capture_default_str();
  app.add_option("--frames", a->frames, "frames to make")->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--stride", a->stride, "keep every N-th frame (120 fps data: 4 = 30 fps)")->capture_default_str();
  app.add_option("--width", a->scene.width, "video width (even)")->capture_default_str();
  app.add_option("--height", a->scene.height, "video height (even)")->capture_default_str();
  app.add_option("--azimuth", a->scene.azimuth, "camera azimuth, degrees")->capture_default_str();
  app.add_option("--elevation", a->scene.elevation, "camera elevation, degrees")->capture_default_str();
  app.add_option("--noise", a->scene.noise_px, "2D keypoint noise std, pixels")->capture_default_str();
  app.add_option("--drop", a->scene.drop, "probability that a keypoint is missing (0,0,0)")->capture_default_str();
  app.add_option("--seed", a->scene.seed, "seed of the noise")->capture_default_str();
  app.add_option("--crf", a->crf, "x264 CRF of video.mp4")->capture_default_str();
  app.add_option("--mapping", a->mapping,
                 "where the BODY_25 keypoints sit: auto (as a detector puts them: the bundled "
                 "models/mapping-body25.json, which plcr video then undoes), none (on the joints), or a mapping file")
      ->capture_default_str();
  app.add_option("--camera", a->camera,
                 "weak: a weak-perspective camera fitted to the motion; perspective: a pinhole camera in a room, "
                 "the figure on --path")
      ->check(CLI::IsMember({SynthCameraName(SynthCamera::kWeak), SynthCameraName(SynthCamera::kPerspective)}))
      ->capture_default_str();
  app.add_option("--focal-px", a->scene.focal_px, "perspective: focal length, pixels (0 = from --fov-deg)")
      ->capture_default_str();
  app.add_option("--fov-deg", a->scene.fov_deg, "perspective: horizontal field of view, degrees")
      ->capture_default_str();
  app.add_option(
         "--path", a->path,
         "perspective: towards (from --far-m to --near-m, 0.3 m right of the axis), across (5 m left to right at "
         "the middle distance) or none (the clip's own motion at the middle distance)")
      ->check(CLI::IsMember(
          {SynthPathName(SynthPath::kTowards), SynthPathName(SynthPath::kAcross), SynthPathName(SynthPath::kNone)}))
      ->capture_default_str();
  app.add_option("--near-m", a->scene.near_m, "perspective: nearest distance, metres")->capture_default_str();
  app.add_option("--far-m", a->scene.far_m, "perspective: farthest distance, metres")->capture_default_str();
  app.add_option("--camera-height-m", a->scene.camera_height_m,
                 "perspective: camera height above the floor, metres (--elevation pitches it down)")
      ->capture_default_str();
  return [a] { return RunSynth(*a); };
}

}  // namespace plcr
