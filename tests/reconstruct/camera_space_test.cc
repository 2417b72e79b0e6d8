#include "reconstruct/camera_space.h"
#include "skeleton/synthetic.h"

#include <numbers>
#include <Eigen/Geometry>
#include "../common/eigen_matchers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace plcr {
namespace {

// A camera at `height` metres above the floor (world y = 0, y up) looking
// along world -z, pitched down by `pitch` radians: camera_from_world (x right, y down, z forward).
Eigen::Matrix3d CameraFromWorld(double pitch) {
  const Eigen::Vector3d forward = Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d r;
  r.row(0) = right;
  r.row(1) = down;
  r.row(2) = forward;
  return r;
}

constexpr double kFocal = 1000;
const PinholeIntrinsics kIntrinsics{kFocal, Eigen::Vector2d(640, 360)};

TEST(CameraSpace, WeakPerspectiveScaleGivesTheDepth) {
  SyntheticPoseAngles a;
  a.r_elbow_flex = 1.0;
  const JointPositions pose = SyntheticPose(a, Eigen::Vector3d::Zero());  // model frame: waist at 0, cm
  const Eigen::Matrix3d rotation = CameraFromWorld(0.2);
  for (const Eigen::Vector3d& waist : {Eigen::Vector3d(0.5, 0.3, 2.0), Eigen::Vector3d(-1.0, 0.8, 7.5)}) {
    WeakPerspectiveCamera weak;
    weak.rotation = rotation;
    weak.scale = kMetresPerModelUnit * kFocal / waist.z();  // pixels per cm at the waist's depth
    weak.translation = kFocal * waist.head<2>() / waist.z() + kIntrinsics.principal_point_px;
    const PoseInCamera p = PoseInCameraFromWeak(pose, weak, kIntrinsics);
    EXPECT_NEAR((p.waist_in_camera - waist).norm(), 0, 1e-9);
    EXPECT_THAT(p.camera_from_model, test::IsNearMatrix(rotation, 1e-9));
    // The joints, projected with the pinhole, land where the weak camera put the waist.
    const Keypoints2D uv = ProjectPinhole(JointsInCamera(pose, p), kIntrinsics);
    EXPECT_NEAR((uv.col(kWaist) - weak.translation).norm(), 0, 1e-9);
  }
}

TEST(CameraSpace, PerspectiveFitRecoversAClosePose) {
  SyntheticPoseAngles a;
  a.l_shoulder_flex = 1.2;
  a.r_knee_flex = 0.6;
  a.heading = 0.7;
  const JointPositions pose = SyntheticPose(a, Eigen::Vector3d::Zero());
  PoseInCamera truth;
  truth.camera_from_model = CameraFromWorld(0.3);
  truth.waist_in_camera = Eigen::Vector3d(0.2, 0.1, 1.8);  // a close-up: perspective matters
  Observation o;
  o.keypoints_in_image = ProjectPinhole(JointsInCamera(pose, truth), kIntrinsics);
  PoseInCamera start = truth;
  start.waist_in_camera *= 1.15;
  start.camera_from_model = Eigen::AngleAxisd(0.08, Eigen::Vector3d(1, 2, 0).normalized()) * truth.camera_from_model;
  const PoseInCamera fitted = FitPerspective(pose, start, o, kIntrinsics);
  EXPECT_THAT(fitted.waist_in_camera, test::IsNearMatrix(truth.waist_in_camera, 1e-4));
  EXPECT_LT(Eigen::AngleAxisd(fitted.camera_from_model * truth.camera_from_model.transpose()).angle(), 1e-4);
  EXPECT_LT(fitted.reprojection_rmse_px, 1e-3);
  EXPECT_GT(fitted.iterations, 0);
  // A fit that cannot improve returns its start.
  const PoseInCamera again = FitPerspective(pose, truth, o, kIntrinsics);
  EXPECT_THAT(again.waist_in_camera, test::IsNearMatrix(truth.waist_in_camera, 1e-9));
}

TEST(CameraSpace, GroundEstimatorFindsTheFloorOfAWalkTowardsTheCamera) {
  // A person walking from 8 m to 2 m in front of a camera 1.6 m above the floor, pitched down 12 degrees.
  const double camera_height = 1.6;
  const Eigen::Matrix3d camera_from_world = CameraFromWorld(12 * std::numbers::pi / 180);
  const Eigen::Vector3d camera_position(0, camera_height, 0);
  std::mt19937_64 rng(3);
  const std::vector<JointPositions> walk = SyntheticMotion(SyntheticFamily::kWalk, 60, rng);
  GroundEstimator ground;
  std::vector<Eigen::Vector3d> waist_in_camera;
  std::vector<Eigen::Vector3d> waist_in_world_truth;
  for (size_t f = 0; f < walk.size(); ++f) {
    JointPositions model = walk[f];
    model.colwise() -= Eigen::Vector3d(walk[f].col(kWaist));
    // The floor under the lower ankle, kAnkleAboveFloorMetres below it.
    const double lower_ankle_cm = std::min(model(1, kLAnkle), model(1, kRAnkle));
    const double depth = 8.0 - 6.0 * f / (walk.size() - 1);
    const Eigen::Vector3d waist_world(0.3, kAnkleAboveFloorMetres - kMetresPerModelUnit * lower_ankle_cm, -depth);
    PoseInCamera p;
    p.camera_from_model = camera_from_world;
    p.waist_in_camera = camera_from_world * (waist_world - camera_position);
    const JointPositions in_camera = JointsInCamera(model, p);
    ground.Add(p.camera_from_model, in_camera);
    waist_in_camera.push_back(p.waist_in_camera);
    waist_in_world_truth.push_back(waist_world);
  }
  const std::optional<WorldFrame> world = ground.Estimate();
  ASSERT_TRUE(world);
  EXPECT_NEAR(world->camera_height_m(), camera_height, 1e-9);
  for (size_t f = 0; f < walk.size(); ++f) {
    const Eigen::Vector3d w = world->ToWorld(waist_in_camera[f]);
    EXPECT_NEAR(w.y(), waist_in_world_truth[f].y(), 1e-9);            // height above the floor
    EXPECT_NEAR(w.head<2>().x(), waist_in_world_truth[f].x(), 1e-9);  // the camera's right
    EXPECT_NEAR(w.z(), waist_in_world_truth[f].z(), 1e-9);            // in front: z < 0
  }
  // The walk's depth change, 6 m.
  EXPECT_NEAR(world->ToWorld(waist_in_camera.front()).z() - world->ToWorld(waist_in_camera.back()).z(), -6.0, 1e-9);
}

TEST(CameraSpace, FovAndChecks) {
  EXPECT_NEAR(FocalFromHorizontalFov(90, 1280), 640, 1e-9);
  std::string why;
  EXPECT_FALSE((PinholeIntrinsics{0, Eigen::Vector2d::Zero()}.Check(&why)));
  EXPECT_NE(why.find("focal"), std::string::npos);
  EXPECT_TRUE(kIntrinsics.Check(&why));
  GroundEstimator empty;
  EXPECT_FALSE(empty.Estimate());
}

TEST(CameraSpace, FocalPixelsFrom35mmByTheDiagonal) {
  // A 36 x 24 mm frame of 3600 x 2400 px is 100 px/mm: 36 mm is 3600 px.
  EXPECT_NEAR(FocalPxFrom35mm(36, 3600, 2400), 3600, 0.01);
  // Rotation does not change it (a portrait phone video).
  EXPECT_DOUBLE_EQ(FocalPxFrom35mm(26, 1920, 1080), FocalPxFrom35mm(26, 1080, 1920));
  // 26 mm on 16:9 video: a horizontal field of view near 72 degrees.
  const double fov = 2 * std::atan(960 / FocalPxFrom35mm(26, 1920, 1080)) * 180 / 3.14159265358979;
  EXPECT_NEAR(fov, 72, 1);
}

}  // namespace
}  // namespace plcr
