// plcr mapping's rounds on detections in memory
// (reconstruct/detector_mapping_fit.h): synthetic walks seen with known
// detector offsets; the error falls, the offsets come back, the last round
// only evaluates, and the threads change nothing.
#include "reconstruct/detector_mapping_fit.h"

#include "skeleton/synthetic.h"
#include "util/parallel.h"
#include "../common/synthetic_model.h"
#include "../common/test_camera.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace plcr {
namespace {

// A neck lower and shoulders wider than the model's, as a detector's.
KeypointOffsets NeckAndShoulderOffsets() {
  KeypointOffsets o;
  o.offset_in_model[kNeck] = {0, -6, -1};
  o.offset_in_model[kRShoulder] = {-3, -2, -1};
  o.offset_in_model[kLShoulder] = {3, -2, -1};
  return o;
}

struct Detections {
  std::vector<Observation> observations;
  std::vector<double> box_heights;
};

// Walk poses of the model's skeleton from several sides, the offsets added before projecting.
Detections SeenWithOffsets(const ReconstructionModel& model, const KeypointOffsets& offsets, int n) {
  std::mt19937_64 rng(11);
  const std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, n, rng);
  std::uniform_real_distribution<double> azimuth(-1.2, 1.2);
  Detections d;
  for (const JointPositions& pose : poses) {
    JointPositions joints = model.model().skeleton.Normalize(ToCanonicalFrame(pose));
    for (int l = 0; l < kNumJoints; ++l) joints.col(l) += offsets.offset_in_model[l];
    const WeakPerspectiveCamera camera = test::UprightCamera(0.1, azimuth(rng), 2.0, {320, 240});
    Observation o;
    o.keypoints_in_image = camera.Project(joints);
    d.observations.push_back(o);
    d.box_heights.push_back(o.keypoints_in_image.row(1).maxCoeff() - o.keypoints_in_image.row(1).minCoeff());
  }
  return d;
}

TEST(DetectorMappingFit, RoundsLowerTheErrorAndRecoverTheOffsets) {
  const ReconstructionModel& model = test::SyntheticModel();
  const KeypointOffsets truth = NeckAndShoulderOffsets();
  const Detections d = SeenWithOffsets(model, truth, 24);
  ReconstructOptions method;
  ASSERT_TRUE(ReconstructOptionsForMethod("default", &method));
  std::vector<int> last_done(3, 0), calls(3, 0);
  const std::vector<MappingFitRound> rounds =
      FitOffsetsByRounds(model, method, d.observations, d.box_heights, "body25", 2, OffsetFitOptions{},
                         [&](int round, int done, int total) {
                           ASSERT_GE(round, 0);
                           ASSERT_LE(round, 2);
                           EXPECT_EQ(total, 24);
                           last_done[round] = std::max(last_done[round], done);
                           ++calls[round];
                         });
  ASSERT_EQ(rounds.size(), 3u);  // two fits and the evaluation of the last one's offsets
  for (int r = 0; r < 3; ++r) {
    EXPECT_EQ(last_done[r], 24) << "round " << r;  // the last call of a round says all are done
    EXPECT_GE(calls[r], 1) << "round " << r;
    EXPECT_EQ(rounds[r].offsets.layout, "body25");
    EXPECT_GT(rounds[r].detections, 20) << "round " << r;
  }
  EXPECT_FALSE(rounds[0].offsets.IsZero());
  // The last round carries the offsets of the one before.
  for (int l = 0; l < kNumJoints; ++l)
    EXPECT_EQ(rounds[2].offsets.offset_in_model[l], rounds[1].offsets.offset_in_model[l]) << JointName(l);
  EXPECT_LT(rounds[2].mean_reprojection_px, 0.7 * rounds[0].mean_reprojection_px);
  EXPECT_LT(rounds[2].mean_reprojection_per_box, rounds[0].mean_reprojection_per_box);
  // The neck's offset comes back with its sign and roughly its size.
  const double neck_y = rounds[2].offsets.offset_in_model[kNeck].y();
  EXPECT_NEAR(neck_y, truth.offset_in_model[kNeck].y(), 3) << neck_y;
}

TEST(DetectorMappingFit, TheThreadsChangeNothing) {
  const ReconstructionModel& model = test::SyntheticModel();
  const Detections d = SeenWithOffsets(model, NeckAndShoulderOffsets(), 12);
  ReconstructOptions method;
  ASSERT_TRUE(ReconstructOptionsForMethod("default", &method));
  std::vector<MappingFitRound> one, two;
  RunInArena(1, [&] { one = FitOffsetsByRounds(model, method, d.observations, d.box_heights, "coco17", 1, {}); });
  RunInArena(2, [&] { two = FitOffsetsByRounds(model, method, d.observations, d.box_heights, "coco17", 1, {}); });
  ASSERT_EQ(one.size(), 2u);
  ASSERT_EQ(two.size(), 2u);
  for (size_t r = 0; r < one.size(); ++r) {
    EXPECT_EQ(one[r].detections, two[r].detections);
    EXPECT_EQ(one[r].mean_reprojection_px, two[r].mean_reprojection_px);
    for (int l = 0; l < kNumJoints; ++l)
      EXPECT_EQ(one[r].offsets.offset_in_model[l], two[r].offsets.offset_in_model[l]);
  }
}

}  // namespace
}  // namespace plcr
