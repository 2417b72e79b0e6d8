#include "reconstruct/world_trajectory.h"

#include "util/option_names.h"

#include <fmt/format.h>

#include <cmath>

namespace plcr {

const char* OutputFrameName(OutputFrame frame) {
  switch (frame) {
    case OutputFrame::kWorld: return "world";
    case OutputFrame::kCamera: return "camera";
    case OutputFrame::kView: return "view";
  }
  return "world";
}

std::optional<OutputFrame> OutputFrameFromName(const std::string& name) {
  for (OutputFrame f : {OutputFrame::kWorld, OutputFrame::kCamera, OutputFrame::kView})
    if (name == OutputFrameName(f)) return f;
  return std::nullopt;
}

bool WorldOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(focal_px == 0 || (focal_px >= kMinFocalPx && focal_px <= kMaxFocalPx)))
    return fail(fmt::format("{} must be 0 (from the video's metadata or {}) or in [{:g}, {:g}] pixels, got {:g}",
                            OptionName("world.focal_px"), OptionName("world.fov_deg"), kMinFocalPx, kMaxFocalPx,
                            focal_px));
  if (!(fov_deg > 1 && fov_deg < 179))
    return fail(fmt::format("{} must be in (1, 179) degrees, got {}", OptionName("world.fov_deg"), fov_deg));
  if (!(std::isfinite(focal_35mm_mm) && focal_35mm_mm >= 0))
    return fail(fmt::format("the 35 mm-equivalent focal length must be >= 0 mm, got {}", focal_35mm_mm));
  if (ground_frames < 1 || ground_frames > 100000)
    return fail(fmt::format("{} must be in [1, 100000], got {}", OptionName("world.ground_frames"), ground_frames));
  return true;
}

PinholeIntrinsics IntrinsicsFor(const WorldOptions& options, int width, int height) {
  PinholeIntrinsics k;
  k.focal_px = options.focal_px > 0        ? options.focal_px
               : options.focal_35mm_mm > 0 ? FocalPxFrom35mm(options.focal_35mm_mm, width, height)
                                           : FocalFromHorizontalFov(options.fov_deg, width);
  k.principal_point_px = Eigen::Vector2d(width / 2.0, height / 2.0);
  return k;
}

PoseInCamera PlaceInCamera(const WorldOptions& options, const PinholeIntrinsics& intrinsics,
                           const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                           const Observation& observation) {
  const PoseInCamera weak = PoseInCameraFromWeak(joints_in_model, camera, intrinsics);
  if (!options.perspective) return weak;
  return FitPerspective(joints_in_model, weak, observation, intrinsics);
}

WorldFrame LevelCameraFrame() { return MakeWorldFrame(Eigen::Vector3d(0, -1, 0), 0); }

}  // namespace plcr
