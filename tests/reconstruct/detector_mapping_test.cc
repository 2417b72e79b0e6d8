// Detector keypoint offsets (reconstruct/detector_mapping.h): recovered from
// synthetic frames by the fitter, the observation moved by them, and
// Reconstruct with them on keypoints that carry such offsets.
#include "reconstruct/detector_mapping.h"
#include "reconstruct/reconstruct.h"
#include "skeleton/pose_error.h"
#include "skeleton/synthetic.h"
#include "../common/synthetic_model.h"
#include "../common/test_camera.h"

#include "../common/eigen_matchers.h"

#include <gtest/gtest.h>

#include <random>

namespace plcr {
namespace {

// Offsets like a detector's (cm): neck lower, waist higher, shoulders wider,
// head higher and in front; left mirrors right.
KeypointOffsets DetectorLikeOffsets() {
  KeypointOffsets o;
  o.offset_in_model[kWaist] = {0.5, 4, 2};
  o.offset_in_model[kNeck] = {0, -6, -1};
  o.offset_in_model[kHead] = {0.5, 4, 1.5};
  o.offset_in_model[kHeadTop] = {0, -3, 3};
  o.offset_in_model[kRShoulder] = {-3, -2, -1};
  o.offset_in_model[kLShoulder] = {3, -2, -1};
  o.offset_in_model[kRHip] = {0.2, 2, 3};
  o.offset_in_model[kLHip] = {-0.2, 2, 3};
  return o;
}

// The detector's view of a pose: the joints plus the offsets, projected.
Observation DetectorView(const JointPositions& joints, const WeakPerspectiveCamera& camera, const KeypointOffsets& o) {
  JointPositions shifted = joints;
  for (int l = 0; l < kNumJoints; ++l) shifted.col(l) += o.offset_in_model[l];
  Observation observation;
  observation.keypoints_in_image = camera.Project(shifted);
  return observation;
}

TEST(DetectorMapping, OnlyTheTorsoAndHeadJointsHaveOffsets) {
  int n = 0;
  for (int l = 0; l < kNumJoints; ++l) n += HasKeypointOffset(l) ? 1 : 0;
  EXPECT_EQ(n, 8);
  EXPECT_FALSE(HasKeypointOffset(kRElbow));
  EXPECT_FALSE(HasKeypointOffset(kLAnkle));
  EXPECT_FALSE(HasKeypointOffset(kSpine));
  EXPECT_TRUE(KeypointOffsets().IsZero());
  EXPECT_FALSE(DetectorLikeOffsets().IsZero());
}

// Exact frames from many views: the fit recovers the offsets (the per-frame
// translation, unknown to it, is eliminated), including their depth.
TEST(DetectorMapping, FitterRecoversOffsetsFromProjectedFrames) {
  const KeypointOffsets truth = DetectorLikeOffsets();
  std::mt19937_64 rng(5);
  const std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 40, rng);
  std::uniform_real_distribution<double> azimuth(-3, 3), elevation(-0.3, 0.3), shift(-50, 50);
  KeypointOffsetFitter fitter;
  for (const JointPositions& pose : poses) {
    const JointPositions joints = ToCanonicalFrame(pose);
    const WeakPerspectiveCamera camera = test::UprightCamera(elevation(rng), azimuth(rng), 2.0, {320, 240});
    // The reconstruction's translation is off by some pixels: it must not matter.
    WeakPerspectiveCamera reconstructed = camera;
    reconstructed.translation += Eigen::Vector2d(shift(rng), shift(rng));
    fitter.Add(joints, reconstructed, DetectorView(joints, camera, truth));
  }
  EXPECT_EQ(fitter.frames(), 40);
  OffsetFitOptions exact;
  exact.ridge = 0;
  const KeypointOffsets fitted = fitter.Solve(exact);
  for (int l = 0; l < kNumJoints; ++l)
    EXPECT_THAT(fitted.offset_in_model[l], test::IsNearMatrix(truth.offset_in_model[l], 1e-6)) << JointName(l);
  // The ridge only shrinks them a little.
  const KeypointOffsets ridged = fitter.Solve(OffsetFitOptions{});
  for (int l = 0; l < kNumJoints; ++l) {
    EXPECT_LE(ridged.offset_in_model[l].norm(), truth.offset_in_model[l].norm() + 1e-9) << JointName(l);
    EXPECT_GT(ridged.offset_in_model[l].dot(truth.offset_in_model[l]),
              0.8 * truth.offset_in_model[l].squaredNorm() - 1e-9)
        << JointName(l);
  }
}

TEST(DetectorMapping, ToModelJointsUndoesTheDetectorsView) {
  const JointPositions joints = ToCanonicalFrame(SyntheticPose(SyntheticPoseAngles{}));
  const WeakPerspectiveCamera camera = test::UprightCamera(0.2, 0.6, 1.7, {300, 200});
  Observation seen = DetectorView(joints, camera, DetectorLikeOffsets());
  seen.weights[kRKnee] = 0;  // a missing joint stays as it is
  const Observation moved = ToModelJoints(seen, camera, DetectorLikeOffsets());
  const Keypoints2D truth = camera.Project(joints);
  for (int l = 0; l < kNumJoints; ++l) {
    if (l == kRKnee) {
      EXPECT_EQ(moved.keypoints_in_image.col(l), seen.keypoints_in_image.col(l));
      continue;
    }
    EXPECT_THAT(moved.keypoints_in_image.col(l), test::IsNearMatrix(truth.col(l), 1e-9)) << JointName(l);
  }
}

// Keypoints with detector offsets: reconstructed with the mapping, the 3D
// error and the reprojection error are lower than without it.
TEST(DetectorMapping, ReconstructionWithTheMappingIsCloserToTheTruth) {
  const ReconstructionModel& model = test::SyntheticModel();
  const KeypointOffsets offsets = DetectorLikeOffsets();
  std::mt19937_64 rng(8);
  const std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 30, rng);
  std::uniform_real_distribution<double> azimuth(-1.2, 1.2);
  ReconstructOptions plain;
  ASSERT_TRUE(ReconstructOptionsForMethod("default", &plain));
  ReconstructOptions mapped = plain;
  mapped.keypoint_offsets = offsets;
  double error_plain = 0, error_mapped = 0, reprojection_plain = 0, reprojection_mapped = 0;
  int n = 0;
  for (const JointPositions& pose : poses) {
    const JointPositions truth = model.model().skeleton.Normalize(ToCanonicalFrame(pose));
    const WeakPerspectiveCamera camera = test::UprightCamera(0.1, azimuth(rng), 2.0, {320, 240});
    const Observation seen = DetectorView(truth, camera, offsets);
    ReconstructResult a, b;
    ASSERT_TRUE(Reconstruct(plain, model, seen, &a));
    ASSERT_TRUE(Reconstruct(mapped, model, seen, &b));
    error_plain += EvaluatePose(a.joints_in_model, truth).mean_joint;
    error_mapped += EvaluatePose(b.joints_in_model, truth).mean_joint;
    reprojection_plain += a.reprojection_rmse;
    reprojection_mapped += b.reprojection_rmse;
    ++n;
  }
  std::cout << "[ info ] mean normalized joint error " << error_plain / n << " -> " << error_mapped / n
            << ", reprojection " << reprojection_plain / n << " -> " << reprojection_mapped / n << " px\n";
  EXPECT_LT(error_mapped, 0.9 * error_plain);
  EXPECT_LT(reprojection_mapped, 0.7 * reprojection_plain);
}

}  // namespace
}  // namespace plcr
