// The world frame's options and one pose's placement in the camera
// (reconstruct/world_trajectory.h): the frames' names, the checks naming
// their field, which focal length wins, and the weak reading refined by the
// pinhole fit.
#include "reconstruct/world_trajectory.h"

#include "skeleton/synthetic.h"
#include "../common/eigen_matchers.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

namespace plcr {
namespace {

TEST(WorldTrajectory, OutputFrameNamesRoundTrip) {
  for (OutputFrame f : {OutputFrame::kWorld, OutputFrame::kCamera, OutputFrame::kView})
    EXPECT_EQ(OutputFrameFromName(OutputFrameName(f)), f) << OutputFrameName(f);
  EXPECT_STREQ(OutputFrameName(OutputFrame::kWorld), "world");
  EXPECT_EQ(OutputFrameFromName("World"), std::nullopt);
  EXPECT_EQ(OutputFrameFromName(""), std::nullopt);
}

TEST(WorldTrajectory, CheckNamesTheField) {
  std::string why;
  EXPECT_TRUE(WorldOptions{}.Check(&why)) << why;
  const auto fails = [](void (*change)(WorldOptions&), const std::string& field) {
    WorldOptions o;
    change(o);
    std::string error;
    EXPECT_FALSE(o.Check(&error)) << field;
    EXPECT_NE(error.find(field), std::string::npos) << error;
  };
  fails([](WorldOptions& o) { o.focal_px = 0.5; }, "world.focal_px");
  fails([](WorldOptions& o) { o.focal_px = 2e6; }, "world.focal_px");
  fails([](WorldOptions& o) { o.fov_deg = 179; }, "world.fov_deg");
  fails([](WorldOptions& o) { o.fov_deg = std::nan(""); }, "world.fov_deg");
  fails([](WorldOptions& o) { o.focal_35mm_mm = -1; }, "35 mm");
  fails([](WorldOptions& o) { o.ground_frames = 0; }, "world.ground_frames");
  WorldOptions edge;
  edge.focal_px = WorldOptions::kMaxFocalPx;
  edge.ground_frames = 100000;
  EXPECT_TRUE(edge.Check(&why)) << why;
}

TEST(WorldTrajectory, FocalPxThenTheMetadataThenTheFieldOfView) {
  WorldOptions o;
  o.fov_deg = 90;  // over 640 px: f = 320 px
  PinholeIntrinsics k = IntrinsicsFor(o, 640, 480);
  EXPECT_NEAR(k.focal_px, 320, 1e-9);
  EXPECT_THAT(k.principal_point_px, test::IsNearMatrix(Eigen::Vector2d(320, 240), 0));
  o.focal_35mm_mm = 26;  // by the diagonal: 26 mm * 800 px / 43.2666 mm
  EXPECT_NEAR(IntrinsicsFor(o, 640, 480).focal_px, FocalPxFrom35mm(26, 640, 480), 1e-12);
  EXPECT_NEAR(IntrinsicsFor(o, 640, 480).focal_px, 26 * 800 / 43.2666, 1e-9);
  o.focal_px = 1234;
  k = IntrinsicsFor(o, 641, 361);
  EXPECT_EQ(k.focal_px, 1234);
  EXPECT_THAT(k.principal_point_px, test::IsNearMatrix(Eigen::Vector2d(320.5, 180.5), 0));
}

// A pose seen through a pinhole close up: the weak reading is off, the
// perspective refinement (the default) brings the reprojection error down;
// without it the weak reading comes back as it is.
TEST(WorldTrajectory, PlaceInCameraRefinesTheWeakReading) {
  SyntheticPoseAngles a;
  a.l_shoulder_flex = 1.0;
  a.heading = 0.6;
  const JointPositions joints_in_model = SyntheticPose(a, Eigen::Vector3d::Zero());
  const PinholeIntrinsics intrinsics{800, Eigen::Vector2d(320, 240)};
  PoseInCamera truth;
  truth.camera_from_model = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  truth.waist_in_camera = Eigen::Vector3d(0.1, -0.1, 1.7);
  Observation observation;
  observation.keypoints_in_image = ProjectPinhole(JointsInCamera(joints_in_model, truth), intrinsics);
  WeakPerspectiveCamera weak;  // the weak reading of it: the waist's image position and scale, the true rotation
  weak.rotation = truth.camera_from_model;
  weak.scale = kMetresPerModelUnit * intrinsics.focal_px / truth.waist_in_camera.z() * 1.1;
  weak.translation = observation.keypoints_in_image.col(kWaist);

  WorldOptions options;
  options.perspective = false;
  const PoseInCamera placed_weak = PlaceInCamera(options, intrinsics, joints_in_model, weak, observation);
  const PoseInCamera expected = PoseInCameraFromWeak(joints_in_model, weak, intrinsics);
  EXPECT_THAT(placed_weak.waist_in_camera, test::IsNearMatrix(expected.waist_in_camera, 0));
  EXPECT_GT((placed_weak.waist_in_camera - truth.waist_in_camera).norm(), 0.1);

  options.perspective = true;
  const PoseInCamera placed = PlaceInCamera(options, intrinsics, joints_in_model, weak, observation);
  EXPECT_THAT(placed.waist_in_camera, test::IsNearMatrix(truth.waist_in_camera, 1e-4));
  EXPECT_LT(placed.reprojection_rmse_px, 1e-3);
}

TEST(WorldTrajectory, TheLevelCameraFrameTurnsYUpAtTheCamera) {
  const WorldFrame level = LevelCameraFrame();
  EXPECT_EQ(level.camera_height_m(), 0);
  // The camera's down (+y) is the world's down, its forward (+z) the world's -z.
  EXPECT_THAT(level.ToWorld(Eigen::Vector3d(0, 1, 0)), test::IsNearMatrix(Eigen::Vector3d(0, -1, 0), 1e-12));
  EXPECT_THAT(level.ToWorld(Eigen::Vector3d(0, 0, 2)), test::IsNearMatrix(Eigen::Vector3d(0, 0, -2), 1e-12));
  EXPECT_THAT(level.ToWorld(Eigen::Vector3d(1, 0, 0)), test::IsNearMatrix(Eigen::Vector3d(1, 0, 0), 1e-12));
}

}  // namespace
}  // namespace plcr
