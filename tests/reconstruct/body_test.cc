// The person's own body at reconstruction time (reconstruct/body.h): the bone
// scales of a synthetic pose recovered from its projection, the 2D joints moved
// to the model's body, and Reconstruct with body passes on another body.
#include "reconstruct/body.h"
#include "reconstruct/reconstruct.h"
#include "skeleton/synthetic.h"
#include "skeleton/pose_error.h"
#include "../common/synthetic_model.h"
#include "../common/test_camera.h"

#include <gtest/gtest.h>

#include <random>

namespace plcr {
namespace {

// A pose with every limb bent a little, so no group lies along the view ray.
JointPositions BentPose() {
  SyntheticPoseAngles a;
  a.r_hip_flex = 0.4;
  a.l_hip_flex = -0.3;
  a.r_knee_flex = 0.6;
  a.l_knee_flex = 0.3;
  a.r_shoulder_flex = 0.5;
  a.l_shoulder_flex = -0.4;
  a.r_elbow_flex = 0.9;
  a.l_elbow_flex = 0.5;
  a.torso_lean = 0.1;
  return ToCanonicalFrame(SyntheticPose(a));
}

BodyScales OtherBody() {
  // Longer thighs, wider hips, a shorter lower torso, shorter forearms.
  BodyScales body = UnitBodyScales();
  body[0] = 0.85;  // lower torso
  body[7] = 0.9;   // forearm
  body[8] = 1.3;   // hip width
  body[9] = 1.2;   // thigh
  return body;
}

TEST(Body, ScalesOfAProjectedPoseAreRecovered) {
  const JointPositions model_body = BentPose();
  const BodyScales truth = OtherBody();
  const WeakPerspectiveCamera camera = test::UprightCamera(0.2, 0.7, 2.5, {320, 240});
  Observation observation;
  observation.keypoints_in_image = camera.Project(ScaleBones(model_body, BoneScales(truth)));
  BodyFitOptions weak;
  weak.prior = 1e-6;  // the data decide
  Eigen::Vector2d waist;
  const BodyScales fitted = FitBodyScales(model_body, camera, observation, weak, &waist);
  for (int g = 0; g < kNumBodyGroups; ++g) EXPECT_NEAR(fitted[g], truth[g], 1e-3) << "group " << g;
  EXPECT_NEAR((waist - observation.keypoints_in_image.col(kWaist)).norm(), 0.0, 1e-3);
  // With the default prior the scales as a whole move from 1 towards the
  // truth (the prior's bias spreads over coupled groups, so not each of them),
  // and the two largest changes are seen.
  const BodyScales held = FitBodyScales(model_body, camera, observation, BodyFitOptions{});
  double to_truth = 0, unit_to_truth = 0;
  for (int g = 0; g < kNumBodyGroups; ++g) {
    to_truth += (held[g] - truth[g]) * (held[g] - truth[g]);
    unit_to_truth += (1.0 - truth[g]) * (1.0 - truth[g]);
  }
  EXPECT_LT(to_truth, 0.7 * unit_to_truth);
  EXPECT_GT(held[8], 1.1);   // hip width
  EXPECT_GT(held[9], 1.05);  // thigh
  // The observation moved to the model's body is the model body's projection.
  const Observation moved = ToModelBody(observation, model_body, camera, truth);
  EXPECT_NEAR((moved.keypoints_in_image - camera.Project(model_body)).cwiseAbs().maxCoeff(), 0.0, 1e-9);
  // Clamped to the range.
  BodyScales huge = UnitBodyScales();
  huge[9] = 2.0;
  observation.keypoints_in_image = camera.Project(ScaleBones(model_body, BoneScales(huge)));
  EXPECT_DOUBLE_EQ(FitBodyScales(model_body, camera, observation, weak)[9], weak.max_scale);
}

TEST(Body, ReconstructionWithBodyPassesFitsAnotherBodyBetter) {
  const ReconstructionModel& model = test::SyntheticModel();
  std::mt19937_64 rng(7);
  const std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 40, rng);
  ReconstructOptions plain;
  ASSERT_TRUE(ReconstructOptionsForMethod("plcr_prior", &plain));
  ReconstructOptions adapted = plain;
  adapted.body_passes = 1;
  double plain_error = 0, adapted_error = 0, plain_px = 0, adapted_px = 0, hip_scale = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const JointPositions truth = ScaleBones(ToCanonicalFrame(poses[i]), BoneScales(OtherBody()));
    const WeakPerspectiveCamera camera = test::UprightCamera(0.15, 0.3 + 0.1 * i, 2.0, {320, 240});
    Observation observation;
    observation.keypoints_in_image = camera.Project(truth);
    ReconstructResult a, b;
    ASSERT_TRUE(Reconstruct(plain, model, observation, &a));
    ASSERT_TRUE(Reconstruct(adapted, model, observation, &b));
    for (double s : a.body_scales) EXPECT_EQ(s, 1.0);
    plain_error += EvaluatePose(a.joints_in_model, truth).pa_mpjpe_17;
    adapted_error += EvaluatePose(b.joints_in_model, truth).pa_mpjpe_17;
    plain_px += a.reprojection_rmse;
    adapted_px += b.reprojection_rmse;
    hip_scale += b.body_scales[8];
  }
  EXPECT_GT(hip_scale / poses.size(), 1.1);  // the wide hips are seen
  EXPECT_LT(adapted_px, 0.7 * plain_px);
  EXPECT_LT(adapted_error, 0.9 * plain_error);
}

TEST(Body, OptionsAreChecked) {
  ReconstructOptions o;
  ASSERT_TRUE(ReconstructOptionsForMethod("plcr:body=2:body_prior=0.5", &o));
  EXPECT_EQ(o.body_passes, 2);
  EXPECT_DOUBLE_EQ(o.body.prior, 0.5);
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr:body=9", &o));
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr:body_prior=0", &o));
}

}  // namespace
}  // namespace plcr
