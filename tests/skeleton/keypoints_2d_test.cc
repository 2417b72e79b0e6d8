// The 2D keypoint sequence's plain data (skeleton/keypoints_2d.h): the box of
// the observed joints, the count of detections, the clamped confidences' note.
#include "skeleton/keypoints_2d.h"

#include <gtest/gtest.h>

namespace plcr {
namespace {

TEST(Keypoints2D, TheObservedBoxLeavesOutTheMissingJoints) {
  Observation o;
  o.weights.setZero();
  EXPECT_TRUE(ObservedBox(o).isEmpty());
  o.keypoints_in_image.col(kHead) = Eigen::Vector2d(10, 20);
  o.keypoints_in_image.col(kLAnkle) = Eigen::Vector2d(30, 220);
  o.keypoints_in_image.col(kRAnkle) = Eigen::Vector2d(-500, 900);  // missing: not in the box
  o.weights[kHead] = 0.9;
  o.weights[kLAnkle] = 0.2;
  const Eigen::AlignedBox2d box = ObservedBox(o);
  EXPECT_EQ(box.min(), Eigen::Vector2d(10, 20));
  EXPECT_EQ(box.max(), Eigen::Vector2d(30, 220));
  o.weights[kLAnkle] = 0;  // one joint: a box of one point
  EXPECT_EQ(ObservedBox(o).sizes(), Eigen::Vector2d(0, 0));
  EXPECT_FALSE(ObservedBox(o).isEmpty());
}

TEST(Keypoints2D, NumDetectionsCountsThePeopleOfEveryFrame) {
  KeypointSequence s;
  EXPECT_EQ(s.NumDetections(), 0);
  s.frames.push_back({0, std::vector<Detection>(2)});
  s.frames.push_back({3, {}});
  s.frames.push_back({4, std::vector<Detection>(3)});
  EXPECT_EQ(s.NumDetections(), 5);
  EXPECT_EQ(Detection{}.track, -1);
  EXPECT_TRUE(Detection{}.box.isEmpty());
}

TEST(Keypoints2D, ClampsKeepTheFirstPlaceAndTheCount) {
  ConfidenceClamps all;
  EXPECT_EQ(all.Warning(), "");
  all.Add(ConfidenceClamps{});
  EXPECT_EQ(all.count, 0);
  all.Add(ConfidenceClamps{1, "a.json: people[0]: 1.05"});
  EXPECT_EQ(all.Warning(), "1 keypoint confidence above 1 clamped to 1 (first: a.json: people[0]: 1.05)");
  all.Add(ConfidenceClamps{2, "b.json: people[1]: 1.2"});
  EXPECT_EQ(all.count, 3);
  EXPECT_EQ(all.Warning(), "3 keypoint confidences above 1 clamped to 1 (first: a.json: people[0]: 1.05)");
}

}  // namespace
}  // namespace plcr
