// The long keypoint CSV (frame,track,joint,x,y,confidence) of plcr lift.
#include "io/keypoints_csv.h"
#include "util/error.h"
#include "../common/expect_error.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace plcr {
namespace {

TEST(KeypointsCsv, ParsesAndGroupsByTrackAndFrame) {
  const std::string text =
      "frame,track,joint,x,y,confidence\r\n"
      "0,1,waist,10,20,0.9\n"
      "0,1,l_ankle,11,21,0.5\n"
      "1,0,head,1.5e2,-3,1\n"
      "\n";
  const std::vector<TrackFrame> frames = ParseKeypointsCsv(text, "k.csv");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].track, 0);
  EXPECT_EQ(frames[0].frame, 1);
  EXPECT_DOUBLE_EQ(frames[0].observation.keypoints_in_image(0, kHead), 150.0);
  EXPECT_EQ(frames[0].observation.NumObserved(), 1);
  EXPECT_DOUBLE_EQ(frames[1].observation.weights[kLAnkle], 0.5);
  EXPECT_EQ(frames[1].observation.weights[kHead], 0.0);
}

void ExpectError(const std::string& text, const std::string& part) {
  test::ExpectError([&] { ParseKeypointsCsv(text, "k.csv"); }, {part}, text);
}

TEST(KeypointsCsv, ErrorsNameLineAndColumn) {
  ExpectError("", "empty file");
  ExpectError("frame,track,joint,x,y\n", "no 'confidence' column");
  ExpectError("frame,track,joint,x,y,confidence\n0,0,elbow,1,2,1\n", "k.csv:2: column 'joint': unknown joint 'elbow'");
  ExpectError("frame,track,joint,x,y,confidence\n0,0,head,abc,2,1\n", "k.csv:2: column 'x': expected a number");
  ExpectError("frame,track,joint,x,y,confidence\n0,0,head,nan,2,1\n", "not finite");
  ExpectError("frame,track,joint,x,y,confidence\n0,0,head,1,2\n", "k.csv:2: 5 fields, expected 6");
  ExpectError("frame,track,joint,x,y,confidence\n0.5,0,head,1,2,1\n", "column 'frame': expected an integer");
  ExpectError("frame,track,joint,x,y,confidence\n0,0,head,1,2,1\n0,0,head,1,2,1\n",
              "k.csv:3: joint head of frame 0 track 0 appears twice");
  ExpectError("frame,track,joint,x,y,confidence\n0,0,head,1,2,-1\n", "negative");
  // Frames 0 to 10,000,000 and values up to 1e7 (util/limits.h).
  ExpectError("frame,track,joint,x,y,confidence\n-1,0,head,1,2,1\n", "k.csv:2: column 'frame': -1 is negative");
  ExpectError("frame,track,joint,x,y,confidence\n10000001,0,head,1,2,1\n",
              "k.csv:2: column 'frame': 10000001 is out of range");
  ExpectError("frame,track,joint,x,y,confidence\n99999999999999999999,0,head,1,2,1\n",
              "column 'frame': expected an integer");
  ExpectError("frame,track,joint,x,y,confidence\n0,3000000000,head,1,2,1\n",
              "column 'track': 3000000000 is out of range");
  ExpectError("frame,track,joint,x,y,confidence\n0,0,head,1,-3e9,1\n", "k.csv:2: column 'y': -3e9 is out of range");
  EXPECT_EQ(ParseKeypointsCsv("frame,track,joint,x,y,confidence\n10000000,0,head,1e7,-1e7,1\n", "k.csv")[0].frame,
            10000000);
}

}  // namespace
}  // namespace plcr
