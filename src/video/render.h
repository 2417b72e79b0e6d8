// Drawing the overlay video: each track's reprojected 3D skeleton on the
// frame (left side blue, right side red, the track id), and a side panel with
// the skeletons in 3D from a virtual camera over a ground grid. OpenCV stays
// in render.cc.
#pragma once

#include "skeleton/observation.h"
#include "video/image.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace plcr {

// One track's pose in one frame, as the renderer needs it.
struct TrackDrawing {
  int track = 0;
  bool reconstructed = false;
  JointPositions joints_in_view = JointPositions::Zero();  // view frame (README "Video"), cm
  Keypoints2D reprojected = Keypoints2D::Zero();           // camera.Project(pose), image pixels
  Observation observed;                                    // the detector's 2D joints
  // joints_in_view are in the world frame (x right, y up, z towards the
  // camera, cm, the floor at y = 0: plcr video --frame world): the panel's
  // grid is then the floor, centred on the people, with their paths on it.
  bool in_world = false;
  std::vector<Eigen::Vector2d> path_on_floor;  // in_world: the waist's recent (x, z), cm, oldest first
};

// The lines the overlay draws: the skeleton's bones, but the shoulders joined
// to the neck (as detectors draw them) instead of the model's chest-to-shoulder bones.
const std::array<Bone, kNumBones>& DrawnBones();

// Where the 3D panel goes: kInset over the frame's bottom-right corner (the
// output has the input's size), kSide beside the frame (a wider output).
enum class OverlayPanel { kInset, kSide };
const char* OverlayPanelName(OverlayPanel panel);  // "inset", "side" (--panel)
std::optional<OverlayPanel> OverlayPanelFromName(const std::string& name);

struct OverlayOptions {
  OverlayPanel panel = OverlayPanel::kInset;
  int panel_width = 0;  // 3D panel width in pixels; 0 = 60% (side) or 45% (inset) of the frame height
  // The panel's size relative to its default (1 to 3): side panels grow in
  // width (the output is wider), inset ones in both (at most the frame).
  double panel_scale = 1.0;
  bool draw_detections = true;  // the detector's joints as small grey dots
  bool Check(std::string* error) const;
};

class OverlayRenderer {
 public:
  OverlayRenderer(int frame_width, int frame_height, const OverlayOptions& options);
  // Output size: the frame (plus the panel on the right for kSide), even.
  int output_width() const { return output_width_; }
  int output_height() const { return output_height_; }
  // frame may be empty (no video): a dark canvas of the frame size is used.
  void Render(const Image& frame, const std::vector<TrackDrawing>& tracks, int frame_index, double time_s,
              Image* out) const;

 private:
  int frame_width_, frame_height_, panel_width_, panel_height_, output_width_, output_height_;
  int panel_x_, panel_y_;
  bool inset_;
  OverlayOptions options_;
};

// A synthetic "video frame" of a figure for `plcr synth`: a backdrop with a
// floor, the skeleton drawn as solid limbs (far limbs first). joints_in_image:
// x, y in pixels and depth (larger = farther) per joint.
void RenderFigure(const Eigen::Matrix<double, 3, kNumJoints>& joints_in_image, double pixels_per_cm, Image* out);

}  // namespace plcr
