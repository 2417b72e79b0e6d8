// The overlay renderer and the synthetic figure of plcr synth (video/render.h).
#include "video/render.h"
#include "skeleton/synthetic.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace plcr {
namespace {

// Pixels that differ between two images of the same size.
int ChangedPixels(const Image& a, const Image& b) {
  int changed = 0;
  for (size_t i = 0; i + 2 < a.bgr.size(); i += 3)
    changed += a.bgr[i] != b.bgr[i] || a.bgr[i + 1] != b.bgr[i + 1] || a.bgr[i + 2] != b.bgr[i + 2];
  return changed;
}

// A standing pose drawn in the middle of a width x height frame.
TrackDrawing StandingTrack(int width, int height) {
  TrackDrawing t;
  t.track = 3;
  t.reconstructed = true;
  const JointPositions pose = SyntheticPose(SyntheticPoseAngles{});
  t.joints_in_view = pose.colwise() - pose.col(kWaist);
  for (int l = 0; l < kNumJoints; ++l) {
    t.reprojected(0, l) = width / 2.0 + 0.8 * t.joints_in_view(0, l);
    t.reprojected(1, l) = height / 2.0 - 0.8 * t.joints_in_view(1, l);
  }
  t.observed.keypoints_in_image = t.reprojected;
  return t;
}

TEST(OverlayRenderer, OutputSizesOfInsetAndSidePanels) {
  OverlayOptions inset;
  const OverlayRenderer a(320, 240, inset);
  EXPECT_EQ(a.output_width(), 320);
  EXPECT_EQ(a.output_height(), 240);
  OverlayOptions side;
  side.panel = OverlayPanel::kSide;
  const OverlayRenderer b(320, 240, side);
  EXPECT_GT(b.output_width(), 320);
  EXPECT_EQ(b.output_width() % 2, 0);
  EXPECT_EQ(b.output_height(), 240);
  std::string why;
  EXPECT_EQ(OverlayPanelFromName("side"), OverlayPanel::kSide);
  EXPECT_EQ(OverlayPanelFromName("inset"), OverlayPanel::kInset);
  EXPECT_FALSE(OverlayPanelFromName("corner").has_value());
  OverlayOptions bad;
  bad.panel = static_cast<OverlayPanel>(7);
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_NE(why.find("panel"), std::string::npos) << why;
}

TEST(OverlayRenderer, DrawsTheTracksOnTheFrameDeterministically) {
  const int w = 320, h = 240;
  const OverlayRenderer renderer(w, h, OverlayOptions{});
  const Image frame(w, h, 40);
  Image empty_out, drawn, again;
  renderer.Render(frame, {}, 0, 0.0, &empty_out);
  ASSERT_EQ(empty_out.width, w);
  ASSERT_EQ(empty_out.height, h);
  ASSERT_EQ(empty_out.bgr.size(), static_cast<size_t>(w) * h * 3);
  const std::vector<TrackDrawing> tracks = {StandingTrack(w, h)};
  renderer.Render(frame, tracks, 0, 0.0, &drawn);
  renderer.Render(frame, tracks, 0, 0.0, &again);
  EXPECT_EQ(drawn.bgr, again.bgr);
  // The skeleton adds lines over the frame beyond what the empty overlay has.
  EXPECT_GT(ChangedPixels(empty_out, drawn), 200);
}

TEST(OverlayRenderer, NoVideoGivesADarkCanvasOfTheFrameSize) {
  const OverlayRenderer renderer(160, 120, OverlayOptions{});
  Image out;
  renderer.Render(Image(), {StandingTrack(160, 120)}, 5, 0.2, &out);
  EXPECT_EQ(out.width, 160);
  EXPECT_EQ(out.height, 120);
  EXPECT_EQ(out.bgr.size(), static_cast<size_t>(160) * 120 * 3);
}

TEST(OverlayRenderer, ShouldersAreDrawnFromTheNeck) {
  int from_neck = 0;
  for (const Bone& b : DrawnBones()) {
    if (b.child == kRShoulder || b.child == kLShoulder) {
      EXPECT_EQ(b.parent, kNeck);
      ++from_neck;
    } else {
      EXPECT_EQ(b.parent, JointParent(b.child));
    }
  }
  EXPECT_EQ(from_neck, 2);
  // On the frame: a pixel on the neck-shoulder line is drawn, one on the chest-shoulder diagonal is not.
  const int w = 320, h = 240;
  OverlayOptions options;
  options.draw_detections = false;
  const OverlayRenderer renderer(w, h, options);
  TrackDrawing t = StandingTrack(w, h);
  t.reprojected.col(kChest) = Eigen::Vector2d(160, 140);
  t.reprojected.col(kNeck) = Eigen::Vector2d(160, 60);
  t.reprojected.col(kRShoulder) = Eigen::Vector2d(100, 60);
  t.reprojected.col(kLShoulder) = Eigen::Vector2d(220, 60);
  t.reprojected.col(kRElbow) = t.reprojected.col(kRWrist) = t.reprojected.col(kRShoulder);
  t.reprojected.col(kLElbow) = t.reprojected.col(kLWrist) = t.reprojected.col(kLShoulder);
  Image out;
  renderer.Render(Image(w, h, 0), {t}, 0, 0.0, &out);
  auto pixel_sum = [&](int x, int y) {
    const size_t i = (static_cast<size_t>(y) * w + x) * 3;
    return out.bgr[i] + out.bgr[i + 1] + out.bgr[i + 2];
  };
  EXPECT_GT(pixel_sum(130, 60), 100);  // on the neck - r_shoulder line
  EXPECT_EQ(pixel_sum(130, 100), 0);   // on the chest - r_shoulder diagonal
}

TEST(OverlayRenderer, WorldFramePanelDrawsThePathOnTheFloor) {
  const int w = 320, h = 240;
  OverlayOptions options;
  options.panel = OverlayPanel::kSide;
  const OverlayRenderer renderer(w, h, options);
  TrackDrawing t = StandingTrack(w, h);
  t.in_world = true;
  t.joints_in_view.row(1).array() -= t.joints_in_view.row(1).minCoeff();  // feet on the floor
  t.joints_in_view.row(2).array() -= 500;                                 // 5 m in front of the camera
  Image without_path, with_path;
  renderer.Render(Image(w, h, 0), {t}, 0, 0.0, &without_path);
  for (int i = 0; i < 20; ++i) t.path_on_floor.emplace_back(-150 + 10 * i, -600 + 5 * i);
  renderer.Render(Image(w, h, 0), {t}, 0, 0.0, &with_path);
  EXPECT_GT(ChangedPixels(without_path, with_path), 50);
}

TEST(OverlayRenderer, PanelScaleMakesTheSidePanelWider) {
  OverlayOptions side;
  side.panel = OverlayPanel::kSide;
  const OverlayRenderer normal(320, 240, side);
  side.panel_scale = 2;
  const OverlayRenderer large(320, 240, side);
  EXPECT_GT(large.output_width(), normal.output_width());
  std::string why;
  side.panel_scale = 5;
  EXPECT_FALSE(side.Check(&why));
  EXPECT_NE(why.find("overlay.panel_scale"), std::string::npos) << why;
}

TEST(RenderFigure, DrawsTheFigureOverTheBackdrop) {
  Image blank(200, 300), figure(200, 300);
  const JointPositions pose = SyntheticPose(SyntheticPoseAngles{});
  Eigen::Matrix<double, 3, kNumJoints> in_image;
  for (int l = 0; l < kNumJoints; ++l) in_image.col(l) << 100 + pose(0, l), 280 - 1.5 * pose(1, l), 500 - pose(2, l);
  Eigen::Matrix<double, 3, kNumJoints> far = in_image;
  far.row(0).array() += 10000;  // every joint off the image: only the backdrop
  RenderFigure(far, 1.5, &blank);
  RenderFigure(in_image, 1.5, &figure);
  ASSERT_EQ(figure.bgr.size(), blank.bgr.size());
  EXPECT_GT(ChangedPixels(blank, figure), 500);
}

}  // namespace
}  // namespace plcr
