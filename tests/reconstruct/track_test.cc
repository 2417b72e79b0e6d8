// One track's frames in order (reconstruct/track.h): the warm start's gap, the
// track's body, the joint filters, the view frame, and TrackReconstructor
// against Reconstruct itself on a synthetic walk.
#include "../common/eigen_matchers.h"
#include "../common/synthetic_model.h"
#include "../common/test_camera.h"
#include "reconstruct/track.h"
#include "skeleton/synthetic.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace plcr {
namespace {

const Eigen::Vector2d kCentre(320, 240);

ReconstructOptions DefaultMethod() {
  ReconstructOptions o;
  EXPECT_TRUE(ReconstructOptionsForMethod("default", &o));
  return o;
}

// Mean |second difference| of the root-relative joints.
double MeanAcceleration(const std::vector<JointPositions>& joints) {
  double sum = 0;
  int n = 0;
  for (size_t f = 1; f + 1 < joints.size(); ++f) {
    auto rel = [&](size_t i) -> JointPositions { return joints[i].colwise() - joints[i].col(kWaist); };
    sum += (rel(f + 1) - 2 * rel(f) + rel(f - 1)).colwise().norm().sum();
    ++n;
  }
  return sum / std::max(n, 1);
}

TEST(TrackWarmStart, LastsTwoFramesAndEndsWithAFailure) {
  TrackWarmStart warm;
  EXPECT_EQ(warm.For(0), nullptr);
  ReconstructResult r;
  r.anchor_node = 4;
  r.score = 2.5;
  warm.Update(10, true, r);
  ASSERT_NE(warm.For(11), nullptr);
  EXPECT_EQ(warm.For(11)->anchor_node, 4);
  EXPECT_EQ(warm.For(11)->score, 2.5);
  EXPECT_NE(warm.For(12), nullptr);
  EXPECT_EQ(warm.For(13), nullptr);  // more than kMaxWarmGapFrames back
  warm.Update(11, false, r);
  EXPECT_EQ(warm.For(12), nullptr);
}

TEST(TrackBody, IsTheGeometricMeanOfTheFrames) {
  TrackBody body;
  BodyScales a = UnitBodyScales(), b = UnitBodyScales();
  a[0] = 0.8;
  b[0] = 1.25;
  b[1] = 1.21;
  EXPECT_DOUBLE_EQ(body.Add(a)[0], 0.8);
  const BodyScales mean = body.Add(b);
  EXPECT_NEAR(mean[0], 1.0, 1e-12);
  EXPECT_NEAR(mean[1], 1.1, 1e-12);
  EXPECT_EQ(body.frames(), 2);
}

TEST(JointsOneEuro, KeepsAStillPoseAndSmoothsNoise) {
  JointsOneEuro filter({1.0, 0.0, 1.0});
  JointPositions still = JointPositions::Constant(3.0);
  for (int i = 0; i < 5; ++i) {
    JointPositions j = still;
    filter.Filter(&j, 0.04);
    EXPECT_THAT(j, test::IsNearMatrix(still, 1e-12));
  }
  // A jump is followed only partly at once, wholly after a reset.
  JointPositions jump = JointPositions::Constant(13.0);
  filter.Filter(&jump, 0.04);
  EXPECT_GT(jump(0, 0), 3.0);
  EXPECT_LT(jump(0, 0), 8.0);
  filter.Reset();
  JointPositions again = JointPositions::Constant(13.0);
  filter.Filter(&again, 0.04);
  EXPECT_DOUBLE_EQ(again(0, 0), 13.0);
}

TEST(ViewFrame, ProjectsWhereTheCameraDoes) {
  std::mt19937_64 rng(3);
  const JointPositions pose = SyntheticMotion(SyntheticFamily::kPunch, 1, rng)[0];
  const WeakPerspectiveCamera camera = test::UprightCamera(0.3, 1.1, 1.7, Eigen::Vector2d(300, 200));
  const JointPositions view = ToViewFrame(pose, camera, kCentre);
  const Eigen::Matrix<double, 2, kNumJoints> image = camera.Project(pose);
  for (int l = 0; l < kNumJoints; ++l)
    EXPECT_THAT(ViewToImage(view, l, camera.scale, kCentre), test::IsNearMatrix(image.col(l), 1e-9)) << l;
  Observation o;
  o.keypoints_in_image = image;
  EXPECT_NEAR(ViewReprojectionError(view, camera.scale, kCentre, o), 0.0, 1e-9);
  // z towards the camera: the joint nearer the camera (smaller camera z) has the larger view z.
  const Eigen::Vector3d c0 = camera.rotation * pose.col(kLWrist), c1 = camera.rotation * pose.col(kRWrist);
  EXPECT_EQ(c0.z() < c1.z(), view(2, kLWrist) > view(2, kRWrist));
}

TEST(ViewFrame, FitViewTranslationTakesOutAConstantOffset) {
  std::mt19937_64 rng(4);
  const JointPositions pose = SyntheticMotion(SyntheticFamily::kWalk, 1, rng)[0];
  const WeakPerspectiveCamera camera = test::UprightCamera(0.1, 0.4, 2.0, Eigen::Vector2d(330, 250));
  const JointPositions view = ToViewFrame(pose, camera, kCentre);
  Observation o;
  o.keypoints_in_image = camera.Project(pose);
  o.keypoints_in_image.colwise() += Eigen::Vector2d(12, -7);  // the picture 12 px right, 7 px up
  o.weights[kLWrist] = 0;                                     // an unobserved joint has no say
  o.keypoints_in_image.col(kLWrist) += Eigen::Vector2d(500, 500);
  const JointPositions moved = FitViewTranslation(view, camera.scale, kCentre, o);
  EXPECT_NEAR(ViewReprojectionError(moved, camera.scale, kCentre, o), 0.0, 1e-9);
  EXPECT_NEAR(moved(0, kWaist) - view(0, kWaist), 12 / camera.scale, 1e-9);
  EXPECT_NEAR(moved(1, kWaist) - view(1, kWaist), 7 / camera.scale, 1e-9);  // view y is up
  EXPECT_THAT(moved.row(2), test::IsNearMatrix(view.row(2), 0.0));          // depth untouched
  o.weights.setZero();
  EXPECT_THAT(FitViewTranslation(view, camera.scale, kCentre, o), test::IsNearMatrix(view, 0.0));
}

TEST(TrackReconstructor, ColdAndUnsmoothedIsReconstructItself) {
  const ReconstructionModel& model = test::SyntheticModel();
  WeakPerspectiveCamera camera;
  const std::vector<Observation> frames = test::NoisyWalk(6, 1.0, 11, &camera);
  TrackOptions cold;
  cold.warm_start = cold.smoothing = false;
  TrackReconstructor track(model, DefaultMethod(), cold, kCentre);
  for (size_t f = 0; f < frames.size(); ++f) {
    const TrackStep frame = track.Step(static_cast<int>(f), f / 25.0, frames[f]);
    ReconstructResult direct;
    ASSERT_EQ(frame.ok, Reconstruct(DefaultMethod(), model, frames[f], &direct));
    ASSERT_TRUE(frame.ok);
    EXPECT_EQ(frame.result.search, SearchKind::kCold);
    EXPECT_THAT(frame.joints_in_view,
                test::IsNearMatrix(ToViewFrame(direct.joints_in_model, direct.camera, kCentre), 1e-12));
    EXPECT_DOUBLE_EQ(frame.reprojection_error, direct.reprojection_rmse);
  }
}

TEST(TrackReconstructor, VideoPathIsWarmAndSmooth) {
  const ReconstructionModel& model = test::SyntheticModel();
  WeakPerspectiveCamera camera;
  const std::vector<Observation> frames = test::NoisyWalk(30, 4.0, 11, &camera);
  TrackOptions cold;
  cold.warm_start = cold.smoothing = false;
  TrackOptions video;
  video.track_body = true;
  TrackReconstructor a(model, DefaultMethod(), cold, kCentre), b(model, DefaultMethod(), video, kCentre);
  std::vector<JointPositions> cold_joints, video_joints;
  long cold_runs = 0, video_runs = 0;
  int warm_frames = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    const TrackStep fa = a.Step(static_cast<int>(f), f / 25.0, frames[f]);
    const TrackStep fb = b.Step(static_cast<int>(f), f / 25.0, frames[f]);
    ASSERT_TRUE(fa.ok && fb.ok) << f;
    cold_joints.push_back(fa.joints_in_view);
    video_joints.push_back(fb.joints_in_view);
    cold_runs += fa.result.pmp_runs;
    video_runs += fb.result.pmp_runs;
    warm_frames += fb.result.search != SearchKind::kCold ? 1 : 0;
    EXPECT_TRUE(std::isfinite(fb.reprojection_error));
  }
  EXPECT_EQ(warm_frames, static_cast<int>(frames.size()) - 1);  // every frame after the first
  EXPECT_LT(video_runs, cold_runs);
  // 4 px of noise per frame: the filtered track accelerates clearly less.
  EXPECT_LT(MeanAcceleration(video_joints), 0.7 * MeanAcceleration(cold_joints));
}

TEST(TrackOptions, CheckRefusesABadFilter) {
  TrackOptions o;
  std::string why;
  EXPECT_TRUE(o.Check(&why));
  o.one_euro.min_cutoff = 0;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, testing::HasSubstr("min_cutoff"));
  o.smoothing = false;
  EXPECT_TRUE(o.Check(&why));
}

}  // namespace
}  // namespace plcr
