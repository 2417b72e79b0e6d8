// The scene of plcr synth (io/synth_scene.h): the weak camera fits the
// motion, the perspective path goes from far to near, the keypoints are the
// joints' projections (without noise) that the OpenPose reader reads back,
// and the same seed gives the same scene.
#include "io/synth_scene.h"

#include "io/keypoints.h"
#include "skeleton/synthetic.h"
#include "util/error.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <random>

namespace plcr {
namespace {

std::vector<JointPositions> Walk(int n) {
  std::mt19937_64 rng(3);
  return SyntheticMotion(SyntheticFamily::kWalk, n, rng);
}

TEST(SynthScene, WeakCameraFitsTheMotionAndKeypointsAreTheJoints) {
  SynthSceneOptions o;
  o.noise_px = 0;
  o.drop = 0;
  const std::vector<JointPositions> poses = Walk(8);
  const SynthScene scene = MakeSynthScene(poses, 30, KeypointOffsets(), o);
  ASSERT_EQ(scene.frames.size(), poses.size());
  double top = 1e300, bottom = -1e300;
  for (size_t f = 0; f < poses.size(); ++f) {
    const SynthFrame& frame = scene.frames[f];
    EXPECT_TRUE(frame.joints_in_world.isApprox(poses[f]));
    const Keypoints2D expected = scene.weak.Project(poses[f]);
    EXPECT_LT((frame.joints_in_image - expected).cwiseAbs().maxCoeff(), 1e-9);
    top = std::min(top, frame.joints_in_image.row(1).minCoeff());
    bottom = std::max(bottom, frame.joints_in_image.row(1).maxCoeff());
    EXPECT_DOUBLE_EQ(frame.pixels_per_cm, scene.weak.scale);
    // Without noise and drops: BODY_25's right wrist (4) is the joint's pixel, rounded; the feet are missing.
    EXPECT_TRUE(frame.body25_detected[4]);
    EXPECT_NEAR(frame.body25[4].x(), frame.joints_in_image(0, kRWrist), 1e-3);
    EXPECT_NEAR(frame.body25[4].y(), frame.joints_in_image(1, kRWrist), 1e-3);
    EXPECT_GE(frame.body25[4].z(), 0.6);
    EXPECT_LE(frame.body25[4].z(), 0.95);
    for (int k = 19; k < kBody25Keypoints; ++k) EXPECT_FALSE(frame.body25_detected[k]) << k;
  }
  // The motion fills at most 70% of the height (or 80% of the width), centred.
  EXPECT_LE(bottom - top, 0.7 * o.height + 1e-6);
  EXPECT_NEAR(0.5 * (top + bottom), o.height / 2.0, 1e-6);
}

TEST(SynthScene, OpenPoseJsonReadsBack) {
  SynthSceneOptions o;
  o.noise_px = 0;
  o.drop = 0;
  const SynthScene scene = MakeSynthScene(Walk(2), 30, KeypointOffsets(), o);
  const KeypointFrame read = ParseOpenPoseFrame(SynthOpenPoseJson(scene.frames[0]), "f.json", 0, KeypointReadOptions{});
  ASSERT_EQ(read.people.size(), 1u);
  const Observation& observed = read.people[0].observation;
  for (int l : {kRWrist, kLKnee, kRShoulder})
    EXPECT_LT((observed.keypoints_in_image.col(l) - scene.frames[0].joints_in_image.col(l)).norm(), 2e-3) << l;
}

TEST(SynthScene, PerspectivePathTowardsComesNearer) {
  SynthSceneOptions o;
  o.camera = SynthCamera::kPerspective;
  o.path = SynthPath::kTowards;
  const SynthScene scene = MakeSynthScene(Walk(10), 30, KeypointOffsets(), o);
  const double first = scene.frames.front().figure_in_image(2, kWaist),
               last = scene.frames.back().figure_in_image(2, kWaist);
  EXPECT_GT(first, last);
  EXPECT_NEAR(-scene.frames.front().joints_in_world(2, kWaist), 100 * o.far_m, 1e-6);
  EXPECT_NEAR(-scene.frames.back().joints_in_world(2, kWaist), 100 * o.near_m, 1e-6);
  EXPECT_GT(scene.frames.back().pixels_per_cm, scene.frames.front().pixels_per_cm);
  const nlohmann::json cam = SynthCameraJson(scene, o);
  EXPECT_EQ(cam.at("camera"), "perspective");
  EXPECT_EQ(cam.at("path"), "towards");
  EXPECT_EQ(cam.at("frames"), 10);
}

TEST(SynthScene, SameSeedSameSceneAndOptionsAreChecked) {
  SynthSceneOptions o;
  const std::vector<JointPositions> poses = Walk(5);
  const SynthScene a = MakeSynthScene(poses, 30, KeypointOffsets(), o),
                   b = MakeSynthScene(poses, 30, KeypointOffsets(), o);
  for (size_t f = 0; f < poses.size(); ++f) EXPECT_EQ(SynthOpenPoseJson(a.frames[f]), SynthOpenPoseJson(b.frames[f]));
  EXPECT_EQ(SynthTruthCsv(a), SynthTruthCsv(b));
  std::string why;
  o.width = 641;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("width"), std::string::npos) << why;
  EXPECT_THROW(MakeSynthScene(poses, 30, KeypointOffsets(), o), OptionError);
  EXPECT_TRUE(SynthPathFromName("across") == SynthPath::kAcross);
  EXPECT_FALSE(SynthCameraFromName("fisheye"));
}

}  // namespace
}  // namespace plcr
