#include "video/render.h"

#include "util/option_names.h"

#include <numbers>
#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace plcr {
namespace {

const cv::Scalar kLeft(255, 140, 30);   // BGR: blue-ish, the subject's left
const cv::Scalar kRight(40, 40, 235);   // red, the subject's right
const cv::Scalar kCentre(90, 230, 90);  // green, spine and head
const cv::Scalar kText(255, 255, 255);

cv::Scalar BoneColour(const Bone& b) {
  if (IsLeftJoint(b.child)) return kLeft;
  if (IsRightJoint(b.child)) return kRight;
  return kCentre;
}

cv::Point ToPoint(double x, double y) {
  const double limit = 1e6;  // keep absurd coordinates out of OpenCV's integer maths
  return cv::Point(static_cast<int>(std::lround(std::clamp(x, -limit, limit) * 16)),
                   static_cast<int>(std::lround(std::clamp(y, -limit, limit) * 16)));
}

void Line(cv::Mat& img, double x0, double y0, double x1, double y1, const cv::Scalar& c, int thickness) {
  cv::line(img, ToPoint(x0, y0), ToPoint(x1, y1), c, thickness, cv::LINE_AA, 4);
}

int Even(int v) { return v + (v & 1); }

}  // namespace

const std::array<Bone, kNumBones>& DrawnBones() {
  static const std::array<Bone, kNumBones> bones = [] {
    std::array<Bone, kNumBones> b = Bones();
    for (Bone& bone : b)
      if (bone.child == kRShoulder || bone.child == kLShoulder) bone.parent = kNeck;
    return b;
  }();
  return bones;
}

const char* OverlayPanelName(OverlayPanel panel) { return panel == OverlayPanel::kSide ? "side" : "inset"; }

std::optional<OverlayPanel> OverlayPanelFromName(const std::string& name) {
  for (OverlayPanel p : {OverlayPanel::kInset, OverlayPanel::kSide})
    if (name == OverlayPanelName(p)) return p;
  return std::nullopt;
}

bool OverlayOptions::Check(std::string* error) const {
  if (panel != OverlayPanel::kInset && panel != OverlayPanel::kSide) {
    if (error) *error = fmt::format("panel must be inset or side, got {}", static_cast<int>(panel));
    return false;
  }
  if (!(panel_scale >= 1 && panel_scale <= 3)) {
    if (error) *error = fmt::format("{} must be in [1, 3], got {}", OptionName("overlay.panel_scale"), panel_scale);
    return false;
  }
  if (panel_width < 0) {
    if (error) *error = "panel_width must be >= 0";
    return false;
  }
  return true;
}

OverlayRenderer::OverlayRenderer(int frame_width, int frame_height, const OverlayOptions& options)
    : frame_width_(frame_width), frame_height_(frame_height), options_(options) {
  inset_ = options.panel == OverlayPanel::kInset;
  output_height_ = Even(frame_height_);
  const double k = options.panel_scale;
  if (inset_) {
    panel_width_ = options.panel_width > 0
                       ? std::min(options.panel_width, frame_width_)
                       : std::min(static_cast<int>(k * 0.5 * frame_width_), static_cast<int>(k * 0.45 * frame_height));
    panel_width_ = std::min(panel_width_, frame_width_);
    panel_height_ = std::min(frame_height_, static_cast<int>(k * 0.45 * frame_height));
    output_width_ = Even(frame_width_);
    panel_x_ = std::max(0, frame_width_ - panel_width_ - 8);
    panel_y_ = std::max(0, frame_height_ - panel_height_ - 8);
  } else {
    panel_width_ = options.panel_width > 0 ? options.panel_width : static_cast<int>(k * 0.6 * frame_height);
    panel_height_ = output_height_;
    output_width_ = Even(frame_width_ + panel_width_);
    panel_x_ = frame_width_;
    panel_y_ = 0;
  }
}

namespace {

// Over the frame: the detections (when drawn), each reconstructed track's
// reprojected bones and number, and the frame's index and time.
void DrawOverlay(cv::Mat& left, const std::vector<TrackDrawing>& tracks, bool draw_detections, int frame_index,
                 double time_s, int thickness, double font) {
  for (const TrackDrawing& t : tracks) {
    if (draw_detections)
      for (int l = 0; l < kNumJoints; ++l)
        if (t.observed.weights[l] > 0)
          cv::circle(left, ToPoint(t.observed.keypoints_in_image(0, l), t.observed.keypoints_in_image(1, l)),
                     thickness * 16, cv::Scalar(200, 200, 200), -1, cv::LINE_AA, 4);
    if (!t.reconstructed) continue;
    for (const Bone& b : DrawnBones())
      Line(left, t.reprojected(0, b.parent), t.reprojected(1, b.parent), t.reprojected(0, b.child),
           t.reprojected(1, b.child), BoneColour(b), thickness);
    const Eigen::Vector2d label = t.reprojected.col(kHeadTop) + Eigen::Vector2d(6, -12);
    cv::putText(left, fmt::format("{}", t.track), cv::Point(static_cast<int>(label.x()), static_cast<int>(label.y())),
                cv::FONT_HERSHEY_SIMPLEX, font, kText, std::max(1, thickness / 2), cv::LINE_AA);
  }
  cv::putText(left, fmt::format("frame {}  {:.2f} s", frame_index, time_s),
              cv::Point(10, static_cast<int>(30 * font + 6)), cv::FONT_HERSHEY_SIMPLEX, font, kText,
              std::max(1, thickness / 2), cv::LINE_AA);
}

// The 3D panel's view: a virtual orthographic camera 35 degrees round and 20
// degrees above, 260 cm of height in the panel, the ground a fifth from the
// bottom, centred on the people (x; in the world frame also z, where they stand).
struct PanelView {
  double az = 35.0 * std::numbers::pi / 180, el = 20.0 * std::numbers::pi / 180;
  double pw = 0, ph = 0, scale = 0;
  double centre_x = 0, centre_z = 0;
  double ground = 0;   // y = 0 in the world frame, else under the lowest joint
  bool world = false;  // any track in the world frame
  Eigen::Vector2d Project(const Eigen::Vector3d& p, double ground_y) const {
    const double x = p.x() - centre_x, y = p.y() - ground_y, z = p.z() - centre_z;
    const double xr = std::cos(az) * x + std::sin(az) * z, zr = -std::sin(az) * x + std::cos(az) * z;
    const double yr = std::cos(el) * y - std::sin(el) * zr;
    return Eigen::Vector2d(pw / 2 + scale * xr, ph * 0.8 - scale * yr);
  }
};

PanelView FitPanelView(const cv::Mat& panel, const std::vector<TrackDrawing>& tracks) {
  PanelView view;
  view.pw = panel.cols;
  view.ph = panel.rows;
  view.scale = view.ph / 260.0;
  int centred = 0;
  for (const TrackDrawing& t : tracks)
    if (t.reconstructed) {
      view.centre_x += t.joints_in_view(0, kWaist);
      if (t.in_world) view.centre_z += t.joints_in_view(2, kWaist);
      ++centred;
    }
  if (centred) {
    view.centre_x /= centred;
    view.centre_z /= centred;
  }
  bool have_ground = false;
  for (const TrackDrawing& t : tracks)
    if (t.reconstructed) {
      view.world = view.world || t.in_world;
      const double lowest = t.joints_in_view.row(1).minCoeff();
      view.ground = have_ground ? std::min(view.ground, lowest) : lowest;
      have_ground = true;
    }
  if (view.world) view.ground = 0;
  return view;
}

// A 50 cm grid, 4 m wide (in the world frame on 50 cm lines of the floor).
void DrawFloorGrid(cv::Mat& panel, const PanelView& view) {
  const double ground = view.ground;
  const double grid_x = view.world ? 50.0 * std::round(view.centre_x / 50) : view.centre_x;
  const double grid_z = view.world ? 50.0 * std::round(view.centre_z / 50) : 0.0;
  for (int k = -4; k <= 4; ++k) {
    const double v = 50.0 * k;
    Eigen::Vector2d a = view.Project(Eigen::Vector3d(grid_x + v, ground, grid_z - 200), ground),
                    b = view.Project(Eigen::Vector3d(grid_x + v, ground, grid_z + 200), ground);
    Line(panel, a.x(), a.y(), b.x(), b.y(), cv::Scalar(70, 70, 70), 1);
    a = view.Project(Eigen::Vector3d(grid_x - 200, ground, grid_z + v), ground);
    b = view.Project(Eigen::Vector3d(grid_x + 200, ground, grid_z + v), ground);
    Line(panel, a.x(), a.y(), b.x(), b.y(), cv::Scalar(70, 70, 70), 1);
  }
}

// Where each person went: the waist's path on the floor.
void DrawFloorPaths(cv::Mat& panel, const PanelView& view, const std::vector<TrackDrawing>& tracks, int thickness) {
  for (const TrackDrawing& t : tracks) {
    if (!t.reconstructed || !t.in_world) continue;
    for (size_t i = 1; i < t.path_on_floor.size(); ++i) {
      const Eigen::Vector2d& p0 = t.path_on_floor[i - 1];
      const Eigen::Vector2d& p1 = t.path_on_floor[i];
      const Eigen::Vector2d a = view.Project(Eigen::Vector3d(p0.x(), 0, p0.y()), view.ground);
      const Eigen::Vector2d b = view.Project(Eigen::Vector3d(p1.x(), 0, p1.y()), view.ground);
      Line(panel, a.x(), a.y(), b.x(), b.y(), cv::Scalar(60, 200, 230), std::max(1, thickness / 2));
    }
  }
}

// Each reconstructed track's 3D bones and number, and the panel's title.
void DrawFigures3D(cv::Mat& panel, const PanelView& view, const std::vector<TrackDrawing>& tracks, int thickness,
                   double font) {
  for (const TrackDrawing& t : tracks) {
    if (!t.reconstructed) continue;
    for (const Bone& b : DrawnBones()) {
      const Eigen::Vector2d p = view.Project(t.joints_in_view.col(b.parent), view.ground);
      const Eigen::Vector2d c = view.Project(t.joints_in_view.col(b.child), view.ground);
      Line(panel, p.x(), p.y(), c.x(), c.y(), BoneColour(b), std::max(2, thickness));
    }
    const Eigen::Vector2d label = view.Project(t.joints_in_view.col(kHeadTop), view.ground) + Eigen::Vector2d(6, -8);
    cv::putText(panel, fmt::format("{}", t.track), cv::Point(static_cast<int>(label.x()), static_cast<int>(label.y())),
                cv::FONT_HERSHEY_SIMPLEX, font, kText, std::max(1, thickness / 2), cv::LINE_AA);
  }
  cv::putText(panel, "3D (plcr)", cv::Point(10, static_cast<int>(30 * font + 6)), cv::FONT_HERSHEY_SIMPLEX, font,
              cv::Scalar(180, 180, 180), std::max(1, thickness / 2), cv::LINE_AA);
}

}  // namespace

void OverlayRenderer::Render(const Image& frame, const std::vector<TrackDrawing>& tracks, int frame_index,
                             double time_s, Image* out) const {
  // Reuse the output buffer when it has the right size (frames come from a pool).
  if (out->width != output_width_ || out->height != output_height_) *out = Image(output_width_, output_height_, 0);
  cv::Mat canvas(output_height_, output_width_, CV_8UC3, out->bgr.data());
  cv::Mat left = canvas(cv::Rect(0, 0, frame_width_, frame_height_));
  if (!frame.empty() && frame.width == frame_width_ && frame.height == frame_height_) {
    const cv::Mat src(frame.height, frame.width, CV_8UC3, const_cast<uint8_t*>(frame.bgr.data()));
    src.copyTo(left);
    if (!inset_)
      canvas(cv::Rect(frame_width_, 0, output_width_ - frame_width_, output_height_)).setTo(cv::Scalar(0, 0, 0));
  } else {
    canvas.setTo(cv::Scalar(0, 0, 0));
    left.setTo(cv::Scalar(40, 40, 40));
  }
  const int thickness = std::max(2, frame_height_ / 270);
  const double font = std::max(0.5, frame_height_ / 900.0);
  DrawOverlay(left, tracks, options_.draw_detections, frame_index, time_s, thickness, font);

  cv::Mat panel =
      canvas(cv::Rect(panel_x_, panel_y_, inset_ ? panel_width_ : output_width_ - frame_width_, panel_height_));
  if (inset_)
    panel.convertTo(panel, -1, 0.3, 10);  // darken the frame under the panel
  else
    panel.setTo(cv::Scalar(28, 24, 22));
  const PanelView view = FitPanelView(panel, tracks);
  DrawFloorGrid(panel, view);
  DrawFloorPaths(panel, view, tracks, thickness);
  DrawFigures3D(panel, view, tracks, thickness, font);
}

void RenderFigure(const Eigen::Matrix<double, 3, kNumJoints>& j, double pixels_per_cm, Image* out) {
  cv::Mat canvas(out->height, out->width, CV_8UC3, out->bgr.data());
  // Backdrop: a vertical gradient wall and a darker floor below the lowest ankle.
  const double floor_y = std::max(j(1, kRAnkle), j(1, kLAnkle)) + 4 * pixels_per_cm;
  for (int y = 0; y < out->height; ++y) {
    const bool floor = y > floor_y;
    const int shade = floor ? 70 + static_cast<int>(30.0 * (y - floor_y) / std::max(1.0, out->height - floor_y))
                            : 150 + static_cast<int>(60.0 * y / out->height);
    canvas.row(y).setTo(floor ? cv::Scalar(shade - 10, shade, shade + 10) : cv::Scalar(shade + 20, shade + 10, shade));
  }
  std::vector<std::pair<double, int>> order;  // bones far to near
  for (int b = 0; b < kNumBones; ++b) {
    const Bone& bone = Bones()[b];
    order.emplace_back(-(j(2, bone.parent) + j(2, bone.child)), b);
  }
  std::sort(order.begin(), order.end());
  const int limb = std::max(3, static_cast<int>(std::lround(7 * pixels_per_cm)));
  for (const auto& [depth, b] : order) {
    const Bone& bone = Bones()[b];
    const bool torso = !IsLeftJoint(bone.child) && !IsRightJoint(bone.child);
    const cv::Scalar colour = IsLeftJoint(bone.child)    ? cv::Scalar(60, 90, 150)
                              : IsRightJoint(bone.child) ? cv::Scalar(50, 75, 130)
                                                         : cv::Scalar(70, 110, 170);
    Line(canvas, j(0, bone.parent), j(1, bone.parent), j(0, bone.child), j(1, bone.child), colour,
         torso ? static_cast<int>(limb * 1.6) : limb);
  }
  cv::circle(canvas, ToPoint(0.5 * (j(0, kHead) + j(0, kHeadTop)), 0.5 * (j(1, kHead) + j(1, kHeadTop))),
             static_cast<int>(16 * 10 * pixels_per_cm), cv::Scalar(120, 160, 210), -1, cv::LINE_AA, 4);
}

}  // namespace plcr
