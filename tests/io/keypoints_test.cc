// Tests of the 2D keypoint readers (OpenPose folder, COCO results, long CSV)
// and of the detector-to-plcr joint tables: hand-written fixtures in
// tests/data/keypoints, broken files made on the fly, and the real clips of
// ../shared when present.
#include "io/keypoints.h"

#include "util/error.h"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

#include "../common/expect_error.h"
#include "../common/test_util.h"

namespace plcr {
namespace {

const std::string kSharedDir = test::SharedDir();
const std::string kData = test::TestData("keypoints");

KeypointReadOptions MinConfidence(double min_confidence) {
  KeypointReadOptions o;
  o.min_confidence = min_confidence;
  return o;
}

using test::WriteText;

using test::ExpectError;

// An OpenPose file with one person whose pose_keypoints_2d is `pose` (JSON text).
std::string OpenPoseText(const std::string& pose) {
  return R"({"version":1.3,"people":[{"person_id":[-1],"pose_keypoints_2d":[)" + pose + "]}]}";
}

// n numbers "1,2,0.5,..." (x, y, c triples, all observed).
std::string Triples(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (i ? "," : "") + std::to_string(10 + i) + "," + std::to_string(20 + i) + ",0.9";
  return s;
}

std::string CocoText(const std::string& keypoints, const std::string& extra = "") {
  return R"([{"image_id":"1.jpg","category_id":1,"keypoints":[)" + Triples(17) + R"(],"score":1},)" +
         R"({"image_id":"2.jpg","category_id":1,"keypoints":[)" + keypoints + "]" + extra + "}]";
}

void ExpectJoint(const Observation& o, int joint, double x, double y, double weight) {
  EXPECT_DOUBLE_EQ(o.keypoints_in_image(0, joint), x) << JointName(joint);
  EXPECT_DOUBLE_EQ(o.keypoints_in_image(1, joint), y) << JointName(joint);
  EXPECT_DOUBLE_EQ(o.weights[joint], weight) << JointName(joint);
}

void ExpectMissing(const Observation& o, int joint) {
  EXPECT_EQ(o.weights[joint], 0) << JointName(joint);
  EXPECT_EQ(o.keypoints_in_image(0, joint), 0) << JointName(joint);
  EXPECT_EQ(o.keypoints_in_image(1, joint), 0) << JointName(joint);
}

void ExpectBox(const Eigen::AlignedBox2d& box, double x0, double y0, double x1, double y1) {
  ASSERT_FALSE(box.isEmpty());
  EXPECT_DOUBLE_EQ(box.min().x(), x0);
  EXPECT_DOUBLE_EQ(box.min().y(), y0);
  EXPECT_DOUBLE_EQ(box.max().x(), x1);
  EXPECT_DOUBLE_EQ(box.max().y(), y1);
}

// ---------------------------------------------------------------- mapping

TEST(KeypointsMapping, Body25TableMidHipFallbackAndMissing) {
  std::array<double, 75> xyc{};
  for (int k = 0; k < 25; ++k) xyc[3 * k] = 100 + k, xyc[3 * k + 1] = 200 + k, xyc[3 * k + 2] = 0.5 + 0.01 * k;
  Observation o = MapKeypoints(KeypointLayout::kBody25, xyc.data(), 25, 0.05);
  ExpectJoint(o, kWaist, 108, 208, 0.58);  // MidHip
  ExpectMissing(o, kSpine);
  ExpectMissing(o, kChest);
  ExpectJoint(o, kNeck, 101, 201, 0.51);
  ExpectJoint(o, kHead, 117.5, 217.5, 0.67);     // ears 17, 18: min confidence
  ExpectJoint(o, kHeadTop, 115.5, 215.5, 0.65);  // eyes 15, 16
  const std::array<std::pair<int, int>, 12> direct = {{{kRShoulder, 2},
                                                       {kRElbow, 3},
                                                       {kRWrist, 4},
                                                       {kLShoulder, 5},
                                                       {kLElbow, 6},
                                                       {kLWrist, 7},
                                                       {kRHip, 9},
                                                       {kRKnee, 10},
                                                       {kRAnkle, 11},
                                                       {kLHip, 12},
                                                       {kLKnee, 13},
                                                       {kLAnkle, 14}}};
  for (const auto& [joint, k] : direct) ExpectJoint(o, joint, 100 + k, 200 + k, 0.5 + 0.01 * k);
  EXPECT_EQ(o.NumObserved(), 16);

  // MidHip as OpenPose's 0,0,0: the hip midpoint; one ear below threshold: no head.
  xyc[3 * 8] = xyc[3 * 8 + 1] = xyc[3 * 8 + 2] = 0;
  xyc[3 * 18 + 2] = 0.01;
  o = MapKeypoints(KeypointLayout::kBody25, xyc.data(), 25, 0.05);
  ExpectJoint(o, kWaist, 110.5, 210.5, 0.59);
  ExpectMissing(o, kHead);
  // And with one hip missing as well: no waist.
  xyc[3 * 9 + 2] = 0.04;
  o = MapKeypoints(KeypointLayout::kBody25, xyc.data(), 25, 0.05);
  ExpectMissing(o, kWaist);
  ExpectMissing(o, kRHip);
  // A zero confidence is missing even with min_confidence 0; 0, 0 with c > 0 is a point.
  xyc[3 * 1 + 2] = 0;
  xyc[3 * 2] = xyc[3 * 2 + 1] = 0;
  o = MapKeypoints(KeypointLayout::kBody25, xyc.data(), 25, 0.0);
  ExpectMissing(o, kNeck);
  ExpectJoint(o, kRShoulder, 0, 0, 0.52);
  ExpectJoint(o, kRHip, 109, 209, 0.04);  // above min_confidence 0
}

TEST(KeypointsMapping, Coco18Table) {
  std::array<double, 54> xyc{};
  for (int k = 0; k < 18; ++k) xyc[3 * k] = 10 * k, xyc[3 * k + 1] = 5 * k, xyc[3 * k + 2] = 0.9 - 0.01 * k;
  const Observation o = MapKeypoints(KeypointLayout::kCoco18, xyc.data(), 18, 0.05);
  ExpectJoint(o, kWaist, 95, 47.5, 0.79);  // RHip 8, LHip 11
  ExpectJoint(o, kNeck, 10, 5, 0.89);
  ExpectJoint(o, kHead, 165, 82.5, 0.73);     // ears 16, 17
  ExpectJoint(o, kHeadTop, 145, 72.5, 0.75);  // eyes 14, 15
  const std::array<std::pair<int, int>, 12> direct = {{{kRShoulder, 2},
                                                       {kRElbow, 3},
                                                       {kRWrist, 4},
                                                       {kLShoulder, 5},
                                                       {kLElbow, 6},
                                                       {kLWrist, 7},
                                                       {kRHip, 8},
                                                       {kRKnee, 9},
                                                       {kRAnkle, 10},
                                                       {kLHip, 11},
                                                       {kLKnee, 12},
                                                       {kLAnkle, 13}}};
  for (const auto& [joint, k] : direct) ExpectJoint(o, joint, 10 * k, 5 * k, 0.9 - 0.01 * k);
  ExpectMissing(o, kSpine);
  ExpectMissing(o, kChest);
}

TEST(KeypointsMapping, Coco17TableKeepsLeftAndRight) {
  std::array<double, 51> xyc{};
  for (int k = 0; k < 17; ++k) xyc[3 * k] = 10 * k, xyc[3 * k + 1] = 3 * k, xyc[3 * k + 2] = 0.5 + 0.02 * k;
  const Observation o = MapKeypoints(KeypointLayout::kCoco17, xyc.data(), 17, 0.05);
  ExpectJoint(o, kWaist, 115, 34.5, 0.72);  // left_hip 11, right_hip 12
  ExpectJoint(o, kNeck, 55, 16.5, 0.6);     // left_shoulder 5, right_shoulder 6
  ExpectJoint(o, kHead, 35, 10.5, 0.56);    // left_ear 3, right_ear 4
  ExpectJoint(o, kHeadTop, 15, 4.5, 0.52);  // left_eye 1, right_eye 2
  const std::array<std::pair<int, int>, 12> direct = {{{kRShoulder, 6},
                                                       {kRElbow, 8},
                                                       {kRWrist, 10},
                                                       {kLShoulder, 5},
                                                       {kLElbow, 7},
                                                       {kLWrist, 9},
                                                       {kRHip, 12},
                                                       {kRKnee, 14},
                                                       {kRAnkle, 16},
                                                       {kLHip, 11},
                                                       {kLKnee, 13},
                                                       {kLAnkle, 15}}};
  for (const auto& [joint, k] : direct) ExpectJoint(o, joint, 10 * k, 3 * k, 0.5 + 0.02 * k);
}

TEST(KeypointsMapping, NamesAndOptions) {
  EXPECT_EQ(KeypointFormatName(KeypointFormat::kOpenPose), "openpose");
  EXPECT_EQ(KeypointFormatFromName("coco"), KeypointFormat::kCoco);
  EXPECT_EQ(KeypointFormatFromName("csv"), KeypointFormat::kCsv);
  EXPECT_EQ(KeypointFormatFromName("auto"), KeypointFormat::kAuto);
  EXPECT_FALSE(KeypointFormatFromName("yaml"));
  EXPECT_EQ(KeypointLayoutName(KeypointLayout::kBody25), "body25");
  EXPECT_EQ(KeypointLayoutName(KeypointLayout::kCoco17), "coco17");
  EXPECT_EQ(KeypointLayoutSize(KeypointLayout::kCoco18), 18);
  std::string why;
  EXPECT_TRUE(KeypointReadOptions{}.Check(&why));
  EXPECT_FALSE(MinConfidence(-0.1).Check(&why));
  EXPECT_NE(why.find("min_confidence"), std::string::npos) << why;
  EXPECT_FALSE(MinConfidence(std::nan("")).Check(&why));
  ExpectError([] { ReadCocoResults(kData + "/coco17_tracked.json", MinConfidence(2.0)); }, {"min_confidence", "2"});
}

// ---------------------------------------------------------------- fixtures

TEST(KeypointsOpenPose, Body25FolderFramesMappingAndExtent) {
  const KeypointSequence s = ReadOpenPoseFolder(kData + "/openpose_body25", {});
  EXPECT_EQ(s.source, kData + "/openpose_body25");
  EXPECT_EQ(s.format, KeypointFormat::kOpenPose);
  EXPECT_EQ(s.layout, KeypointLayout::kBody25);
  EXPECT_FALSE(s.tracked);
  // clip_0007_keypoints.json and README.txt are ignored; frame 6 has nobody.
  ASSERT_EQ(s.frames.size(), 3u);
  EXPECT_EQ(s.frames[0].frame, 5);
  EXPECT_EQ(s.frames[1].frame, 6);
  EXPECT_EQ(s.frames[2].frame, 12);
  ASSERT_EQ(s.frames[0].people.size(), 1u);
  EXPECT_TRUE(s.frames[1].people.empty());
  ASSERT_EQ(s.frames[2].people.size(), 2u);
  EXPECT_EQ(s.NumDetections(), 3);

  const Detection& a = s.frames[0].people[0];
  EXPECT_EQ(a.track, -1);
  ExpectJoint(a.observation, kWaist, 100, 160, 0.85);  // MidHip
  ExpectJoint(a.observation, kNeck, 100, 80, 0.8);
  ExpectJoint(a.observation, kHead, 100, 51, 0.4);     // midpoint of the ears, min confidence
  ExpectJoint(a.observation, kHeadTop, 100, 45, 0.8);  // midpoint of the eyes
  ExpectJoint(a.observation, kRWrist, 65, 140, 0.5);
  ExpectJoint(a.observation, kLElbow, 130, 110, 0.6);
  ExpectMissing(a.observation, kLWrist);  // written as 0,0,0
  ExpectMissing(a.observation, kRAnkle);  // confidence 0.02 < 0.05
  ExpectMissing(a.observation, kSpine);
  ExpectMissing(a.observation, kChest);
  EXPECT_EQ(a.observation.NumObserved(), 14);
  ExpectBox(a.box, 65, 45, 130, 260);

  const Detection& b = s.frames[2].people[0];
  ExpectJoint(b.observation, kWaist, 300, 161, 0.5);  // MidHip 0,0,0: midpoint of RHip, LHip
  ExpectMissing(b.observation, kHead);                // REar 0,0,0
  ExpectJoint(b.observation, kHeadTop, 300, 45, 0.8);
  ExpectJoint(b.observation, kLWrist, 335, 140, 0.55);
  const Detection& c = s.frames[2].people[1];
  EXPECT_EQ(c.observation.NumObserved(), 3);
  ExpectJoint(c.observation, kNeck, 20, 400, 0.7);
  ExpectBox(c.box, 5, 400, 35, 401);

  ExpectBox(s.extent, 5, 45, 335, 401);

  // A lower threshold keeps the RAnkle of frame 5.
  const KeypointSequence low = ReadOpenPoseFolder(kData + "/openpose_body25", MinConfidence(0.01));
  ExpectJoint(low.frames[0].people[0].observation, kRAnkle, 87, 260, 0.02);
  // ReadKeypoints recognizes the folder.
  const KeypointSequence autodetected = ReadKeypoints(kData + "/openpose_body25", KeypointFormat::kAuto, {});
  EXPECT_EQ(autodetected.format, KeypointFormat::kOpenPose);
  EXPECT_EQ(autodetected.frames.size(), 3u);
}

TEST(KeypointsOpenPose, Coco18Frame) {
  const KeypointSequence s = ReadKeypoints(kData + "/openpose_coco18", KeypointFormat::kOpenPose, {});
  EXPECT_EQ(s.layout, KeypointLayout::kCoco18);
  ASSERT_EQ(s.frames.size(), 1u);
  EXPECT_EQ(s.frames[0].frame, 0);
  ASSERT_EQ(s.frames[0].people.size(), 1u);
  const Observation& o = s.frames[0].people[0].observation;
  ExpectJoint(o, kWaist, 60, 100, 0.8);
  ExpectJoint(o, kNeck, 60, 40, 0.8);
  ExpectJoint(o, kHead, 60, 18, 0.5);
  ExpectJoint(o, kHeadTop, 60, 15, 0.85);
  ExpectJoint(o, kRWrist, 38, 80, 0.5);
  ExpectJoint(o, kLShoulder, 75, 40, 0.7);
  ExpectJoint(o, kRKnee, 49, 130, 0.8);
  ExpectJoint(o, kLAnkle, 72, 160, 0.7);
  EXPECT_EQ(o.NumObserved(), 16);
  ExpectBox(s.extent, 38, 15, 82, 160);
}

TEST(KeypointsCoco, TrackedResultsWithIdxIntAndList) {
  const KeypointSequence s = ReadKeypoints(kData + "/coco17_tracked.json", KeypointFormat::kAuto, {});
  EXPECT_EQ(s.format, KeypointFormat::kCoco);
  EXPECT_EQ(s.layout, KeypointLayout::kCoco17);
  EXPECT_TRUE(s.tracked);
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].frame, 35);  // "frame_000035.png"
  EXPECT_EQ(s.frames[1].frame, 36);  // "take2_frame_000036.png": the last run of digits
  ASSERT_EQ(s.frames[0].people.size(), 2u);
  ASSERT_EQ(s.frames[1].people.size(), 1u);
  EXPECT_EQ(s.frames[0].people[0].track, 4);  // idx 4
  EXPECT_EQ(s.frames[0].people[1].track, 1);  // idx [0.9999, 0.4]
  EXPECT_EQ(s.frames[1].people[0].track, 4);  // idx [4.2]

  const Detection& d = s.frames[0].people[0];
  ExpectJoint(d.observation, kWaist, 200, 170, 0.8);   // hips (210, 170) and (190, 170)
  ExpectJoint(d.observation, kNeck, 200, 100, 0.9);    // shoulders
  ExpectJoint(d.observation, kHead, 200, 68, 0.6);     // ears
  ExpectJoint(d.observation, kHeadTop, 200, 65, 0.8);  // eyes
  // The subject faces the camera: their right is on the image's left.
  ExpectJoint(d.observation, kRShoulder, 180, 100, 0.95);
  ExpectJoint(d.observation, kLShoulder, 220, 100, 0.9);
  ExpectJoint(d.observation, kRElbow, 175, 130, 0.85);
  ExpectJoint(d.observation, kLWrist, 227, 160, 0.7);
  ExpectJoint(d.observation, kRHip, 190, 170, 0.8);
  ExpectJoint(d.observation, kLKnee, 211, 210, 0.7);
  ExpectJoint(d.observation, kLAnkle, 212, 250, 0.5);
  ExpectMissing(d.observation, kRAnkle);  // score 0.01
  ExpectBox(d.box, 173, 65, 227, 250);
  ExpectBox(s.extent, 173, 65, 427, 270);
}

TEST(KeypointsCoco, NumericImageIdsUnsortedAndPartlyTracked) {
  const KeypointSequence s = ReadCocoResults(kData + "/coco17_numeric_ids.json", {});
  EXPECT_FALSE(s.tracked);  // only one of three has idx
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].frame, 3);
  EXPECT_EQ(s.frames[1].frame, 7);
  ASSERT_EQ(s.frames[0].people.size(), 1u);
  ASSERT_EQ(s.frames[1].people.size(), 2u);
  EXPECT_EQ(s.frames[0].people[0].track, 0);
  EXPECT_EQ(s.frames[1].people[0].track, -1);
  // File order within a frame.
  EXPECT_DOUBLE_EQ(s.frames[1].people[0].observation.keypoints_in_image(0, kWaist), 50);
  EXPECT_DOUBLE_EQ(s.frames[1].people[1].observation.keypoints_in_image(0, kWaist), 150);
}

TEST(KeypointsCsv, SequenceFromLongCsv) {
  test::TempDir dir;
  const std::string path = dir / "k.csv";
  WriteText(path,
            "frame,track,joint,x,y,confidence\n"
            "4,1,waist,10,20,0.9\n"
            "4,1,neck,10,5,0.8\n"
            "4,1,l_knee,12,40,0.01\n"  // below min_confidence
            "2,1,waist,11,21,0.7\n"
            "4,0,waist,100,200,1\n"
            "4,0,r_ankle,90,260,0.5\n");
  const KeypointSequence s = ReadKeypoints(path, KeypointFormat::kAuto, {});
  EXPECT_EQ(s.format, KeypointFormat::kCsv);
  EXPECT_EQ(s.layout, KeypointLayout::kPlcr18);
  EXPECT_TRUE(s.tracked);
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].frame, 2);
  EXPECT_EQ(s.frames[1].frame, 4);
  ASSERT_EQ(s.frames[1].people.size(), 2u);
  EXPECT_EQ(s.frames[1].people[0].track, 0);  // sorted by track
  EXPECT_EQ(s.frames[1].people[1].track, 1);
  const Observation& o = s.frames[1].people[1].observation;
  ExpectJoint(o, kWaist, 10, 20, 0.9);
  ExpectJoint(o, kNeck, 10, 5, 0.8);
  ExpectMissing(o, kLKnee);
  ExpectMissing(o, kChest);
  EXPECT_EQ(o.NumObserved(), 2);
  ExpectBox(s.extent, 10, 5, 100, 260);
}

// ---------------------------------------------------------------- errors

TEST(KeypointsErrors, FoldersAndFiles) {
  test::TempDir dir;
  // An empty folder, and one with only files of other names.
  std::filesystem::create_directories(dir / "empty");
  ExpectError([&] { ReadOpenPoseFolder(dir / "empty", {}); },
              {dir / "empty", "no *_<12 digits>_keypoints.json files in"});
  WriteText(dir / "empty/video_12_keypoints.json", OpenPoseText(Triples(25)));
  ExpectError([&] { ReadKeypoints(dir / "empty", KeypointFormat::kAuto, {}); }, {"no *_<12 digits>_keypoints.json"});
  // A file where a folder is expected, and a folder where a file is.
  ExpectError([&] { ReadOpenPoseFolder(kData + "/coco17_tracked.json", {}); },
              {"coco17_tracked.json", "is a file, expected a folder"});
  ExpectError([&] { ReadCocoResults(kData + "/openpose_body25", {}); }, {"openpose_body25", "is a directory"});
  ExpectError([&] { ReadKeypoints(kData + "/openpose_body25", KeypointFormat::kCsv, {}); },
              {"openpose_body25", "is a directory"});
  // Missing paths.
  ExpectError([&] { ReadOpenPoseFolder(dir / "nope", {}); }, {dir / "nope", "no such folder"});
  ExpectError([&] { ReadCocoResults(dir / "nope.json", {}); }, {dir / "nope.json", "no such file"});
  ExpectError([&] { ReadKeypoints(dir / "nope.json", KeypointFormat::kAuto, {}); },
              {dir / "nope.json", "no such file"});
  ExpectError([&] { ReadKeypointCsvSequence(dir / "nope.csv", {}); }, {dir / "nope.csv", "no such file"});
  // A single OpenPose frame file given to the auto reader: pass the folder.
  ExpectError(
      [&] { ReadKeypoints(kData + "/openpose_coco18/solo_000000000000_keypoints.json", KeypointFormat::kAuto, {}); },
      {"solo_000000000000_keypoints.json", "single OpenPose frame file", "pass the folder", "openpose_coco18"});
  // Unknown extension, and a JSON object that is neither.
  WriteText(dir / "k.yaml", "hello");
  ExpectError([&] { ReadKeypoints(dir / "k.yaml", KeypointFormat::kAuto, {}); },
              {"k.yaml", "cannot tell the keypoint format"});
  WriteText(dir / "other.json", R"({"frames": []})");
  ExpectError([&] { ReadKeypoints(dir / "other.json", KeypointFormat::kAuto, {}); },
              {"other.json", "expected a JSON array of COCO results"});
  ExpectError([&] { ReadCocoResults(dir / "other.json", {}); }, {"other.json", "expected a JSON array", "object"});
  // Two files for one frame.
  std::filesystem::create_directories(dir / "twice");
  WriteText(dir / "twice/a_000000000003_keypoints.json", OpenPoseText(Triples(25)));
  WriteText(dir / "twice/b_000000000003_keypoints.json", OpenPoseText(Triples(25)));
  ExpectError([&] { ReadOpenPoseFolder(dir / "twice", {}); }, {"frame 3 appears twice"});
}

TEST(KeypointsErrors, TruncatedJsonNamesFileAndByte) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "op");
  WriteText(dir / "op/v_000000000000_keypoints.json", OpenPoseText(Triples(25)));
  const std::string full = OpenPoseText(Triples(25));
  // Cut inside a string, and cut before the closing brackets.
  WriteText(dir / "op/v_000000000001_keypoints.json", full.substr(0, 60));
  ExpectError([&] { ReadOpenPoseFolder(dir / "op", {}); },
              {"v_000000000001_keypoints.json: byte 61", "invalid JSON", "missing closing quote"});
  WriteText(dir / "op/v_000000000001_keypoints.json", full.substr(0, full.size() - 3));
  ExpectError([&] { ReadOpenPoseFolder(dir / "op", {}); },
              {"v_000000000001_keypoints.json: byte " + std::to_string(full.size() - 2), "unexpected end of input"});
  // Something after the value.
  WriteText(dir / "op/v_000000000001_keypoints.json", full + "}");
  ExpectError([&] { ReadOpenPoseFolder(dir / "op", {}); },
              {"v_000000000001_keypoints.json: byte " + std::to_string(full.size() + 1), "expected end of input"});
  const std::string coco = CocoText(Triples(17));
  WriteText(dir / "r.json", coco.substr(0, 100));
  ExpectError([&] { ReadCocoResults(dir / "r.json", {}); }, {"r.json: byte 101", "invalid JSON"});
  WriteText(dir / "empty.json", "");
  ExpectError([&] { ReadCocoResults(dir / "empty.json", {}); }, {"empty.json: byte", "invalid JSON"});
}

TEST(KeypointsErrors, WrongTypesAndLengths) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "op");
  const std::string file = dir / "op/v_000000000000_keypoints.json";
  auto openpose = [&](const std::string& text) {
    WriteText(file, text);
    return [&] { ReadOpenPoseFolder(dir / "op", {}); };
  };
  ExpectError(openpose(OpenPoseText("1,2,\"0.5\"," + Triples(24))),
              {file, "people[0].pose_keypoints_2d[2]", "expected a number", "string \"0.5\""});
  ExpectError(openpose(OpenPoseText(Triples(20))),
              {file, "people[0]", "has 60 numbers", "75 (BODY_25), 54 (COCO-18) or 78 (HALPE_26)"});
  ExpectError(
      openpose(R"({"version":1.3,"people":[{"pose_keypoints_2d":[)" + Triples(25) + R"(]},{"pose_keypoints_2d":[]}]})"),
      {file, "people[1]", "has 0 numbers"});
  ExpectError(openpose(R"({"version":1.3,"people":[{"pose_keypoints_2d":[)" + Triples(25) +
                       R"(]},{"pose_keypoints_2d":[)" + Triples(18) + "]}]}"),
              {file, "people[1]", "coco18", "one layout per folder"});
  ExpectError(openpose(R"({"version":1.3})"), {file, "no \"people\""});
  ExpectError(openpose(R"({"people":{}})"), {file, "people: expected an array"});
  ExpectError(openpose(R"([1,2])"), {file, "expected an OpenPose JSON object"});
  ExpectError(openpose(R"({"people":[{"person_id":[-1]}]})"), {file, "people[0]: no pose_keypoints_2d"});
  ExpectError(openpose(OpenPoseText("1,2,-0.5," + Triples(24))), {file, "pose_keypoints_2d[2]", "negative"});

  const std::string path = dir / "r.json";
  auto coco = [&](const std::string& text) {
    WriteText(path, text);
    return [&] { ReadCocoResults(path, {}); };
  };
  ExpectError(coco(CocoText(Triples(16))), {path, "[1].keypoints has 48 numbers", "expected 51"});
  ExpectError(coco(CocoText("null" + Triples(17).substr(2))), {path, "[1].keypoints[0]", "expected a number", "null"});
  ExpectError(coco(R"([{"image_id":"x.jpg","keypoints":[)" + Triples(17) + "]}]"),
              {path, "[0].image_id", "no frame number"});
  ExpectError(coco(R"([{"image_id":[1],"keypoints":[)" + Triples(17) + "]}]"), {path, "[0].image_id", "array"});
  ExpectError(coco(R"([{"image_id":-3,"keypoints":[)" + Triples(17) + "]}]"), {path, "[0].image_id", "-3"});
  ExpectError(coco(R"([{"keypoints":[)" + Triples(17) + "]}]"), {path, "[0]: no image_id"});
  ExpectError(coco(R"([{"image_id":"1.jpg"}])"), {path, "[0]: no keypoints"});
  ExpectError(coco(R"([{"image_id":"1.jpg","keypoints":"none"}])"), {path, "[0].keypoints: expected an array"});
  ExpectError(coco(CocoText(Triples(17), R"(,"idx":"seven")")), {path, "[1].idx", "expected a number"});
  ExpectError(coco(CocoText(Triples(17), R"(,"idx":[-2.0])")), {path, "[1].idx", "negative"});
  ExpectError(coco(R"([{"image_id":"3.jpg","idx":2,"keypoints":[)" + Triples(17) +
                   R"(]},{"image_id":"3.jpg","idx":[2.1],"keypoints":[)" + Triples(17) + "]}]"),
              {path, "[1].idx", "track id 2 is already in frame 3", "result [0]"});
  // Partly tracked: the ids are not used (tracks are assigned), so a repeated one is no error.
  WriteText(path, R"([{"image_id":"3.jpg","idx":2,"keypoints":[)" + Triples(17) +
                      R"(]},{"image_id":"3.jpg","idx":2,"keypoints":[)" + Triples(17) +
                      R"(]},{"image_id":"4.jpg","keypoints":[)" + Triples(17) + "]}]");
  const KeypointSequence partly = ReadCocoResults(path, {});
  EXPECT_FALSE(partly.tracked);
  EXPECT_EQ(partly.NumDetections(), 3);
  ExpectError(coco("[1]"), {path, "[0]: expected an object"});
}

TEST(KeypointsErrors, NonFiniteAndHugeValues) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "op");
  const std::string file = dir / "op/v_000000000000_keypoints.json";
  auto openpose = [&](const std::string& pose) {
    WriteText(file, OpenPoseText(pose));
    return [&] { ReadOpenPoseFolder(dir / "op", {}); };
  };
  // NaN and Infinity are not JSON (Python's json writes them): a parse error at their byte.
  const size_t nan_byte = OpenPoseText("").size() - 4 + 1;  // 1-based offset of the first number ("]}]}" follows it)
  ExpectError(openpose("NaN,1,0.5," + Triples(24)), {file + ": byte " + std::to_string(nan_byte), "invalid JSON"});
  ExpectError(openpose("1,Infinity,0.5," + Triples(24)), {file + ": byte", "invalid JSON"});
  // 1e999 overflows a double: nlohmann's parser stops there (at its last byte).
  ExpectError(openpose("1e999,1,0.5," + Triples(24)),
              {file + ": byte " + std::to_string(nan_byte + 4), "number overflow parsing '1e999'"});
  // 3e7 is no pixel coordinate.
  ExpectError(openpose("1,2,0.5,3,-3e7,0.5," + Triples(23)), {file, "people[0].pose_keypoints_2d[4]", "out of range"});
  const std::string path = dir / "r.json";
  WriteText(path, CocoText("5,6,1e300," + Triples(16)));
  ExpectError([&] { ReadCocoResults(path, {}); }, {path, "[1].keypoints[2]", "out of range"});
  WriteText(path, CocoText("5,-1e999,0.4," + Triples(16)));
  ExpectError([&] { ReadCocoResults(path, {}); }, {path + ": byte", "number overflow parsing '-1e999'"});
}

// ---------------------------------------------------------------- real files

TEST(KeypointsReal, RagaOnePersonOpenPose) {
  const std::string dir = test::SharedPath("data/realclips/raga-1person/output_json");
  if (kSharedDir.empty() || !std::filesystem::is_directory(dir)) GTEST_SKIP() << "shared data not found: " << dir;
  const KeypointSequence s = ReadKeypoints(dir, KeypointFormat::kAuto, {});
  EXPECT_EQ(s.format, KeypointFormat::kOpenPose);
  EXPECT_EQ(s.layout, KeypointLayout::kBody25);
  EXPECT_FALSE(s.tracked);
  ASSERT_EQ(s.frames.size(), 125u);
  int people = 0;
  for (size_t i = 0; i < s.frames.size(); ++i) {
    EXPECT_EQ(s.frames[i].frame, static_cast<int>(i));
    people += static_cast<int>(s.frames[i].people.size());
    for (const Detection& d : s.frames[i].people) {
      EXPECT_EQ(d.track, -1);
      EXPECT_GE(d.observation.NumObserved(), 10) << "frame " << i;
      EXPECT_EQ(d.observation.weights[kSpine], 0);
      EXPECT_EQ(d.observation.weights[kChest], 0);
    }
  }
  EXPECT_GE(people, 125);
  EXPECT_LE(people, 130);  // one person, mostly
  // 1920 x 1080 video.
  ASSERT_FALSE(s.extent.isEmpty());
  EXPECT_GE(s.extent.min().x(), 0);
  EXPECT_GE(s.extent.min().y(), 0);
  EXPECT_LE(s.extent.max().x(), 1920);
  EXPECT_LE(s.extent.max().y(), 1080);
  EXPECT_GT(s.extent.sizes().y(), 300);
  // The first file's first person, by hand: Neck 930.463,412.515,0.818249; MidHip 880.418,745.196,0.508013.
  const Observation& o = s.frames[0].people[0].observation;
  ExpectJoint(o, kNeck, 930.463, 412.515, 0.818249);
  ExpectJoint(o, kWaist, 880.418, 745.196, 0.508013);
  ExpectMissing(o, kLWrist);  // 0,0,0 in that file
}

TEST(KeypointsReal, DgsSignLanguageOpenPose) {
  const std::string dir = test::SharedPath("data/realclips/dgs-gebaerden/output_json");
  if (kSharedDir.empty() || !std::filesystem::is_directory(dir)) GTEST_SKIP() << "shared data not found: " << dir;
  const KeypointSequence s = ReadOpenPoseFolder(dir, {});
  EXPECT_EQ(s.layout, KeypointLayout::kBody25);
  ASSERT_EQ(s.frames.size(), 149u);
  int ankles = 0, wrists = 0, detections = 0;
  for (size_t i = 0; i < s.frames.size(); ++i) {
    EXPECT_EQ(s.frames[i].frame, static_cast<int>(i));
    for (const Detection& d : s.frames[i].people) {
      ++detections;
      ankles += d.observation.weights[kRAnkle] > 0;
      ankles += d.observation.weights[kLAnkle] > 0;
      wrists += d.observation.weights[kRWrist] > 0;
    }
  }
  EXPECT_GE(detections, 149);
  EXPECT_EQ(ankles, 0);  // legs out of view
  EXPECT_GT(wrists, detections / 2);
  ASSERT_FALSE(s.extent.isEmpty());
  EXPECT_GE(s.extent.min().x(), 0);
  EXPECT_LE(s.extent.max().x(), 640);
  EXPECT_LE(s.extent.max().y(), 480);
}

TEST(KeypointsReal, AlphaPoseCoco17ResultsReadFast) {
  const std::string path = test::SharedPath("data/realclips/alphapose-coco17/results.json");
  if (kSharedDir.empty() || !std::filesystem::exists(path)) GTEST_SKIP() << "shared data not found: " << path;
  const auto start = std::chrono::steady_clock::now();
  const KeypointSequence s = ReadKeypoints(path, KeypointFormat::kAuto, {});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("AlphaPose results.json (2730 detections) read in %.3f s\n", seconds);
#ifdef NDEBUG
  EXPECT_LT(seconds, 1.0);
#endif
  EXPECT_EQ(s.format, KeypointFormat::kCoco);
  EXPECT_EQ(s.layout, KeypointLayout::kCoco17);
  EXPECT_FALSE(s.tracked);
  EXPECT_EQ(s.frames.size(), 576u);
  EXPECT_EQ(s.NumDetections(), 2730);
  EXPECT_EQ(s.frames.front().frame, 35);  // "35.jpg"
  EXPECT_EQ(s.frames.back().frame, 612);
  size_t most = 0;
  for (size_t i = 0; i < s.frames.size(); ++i) {
    if (i > 0) {
      EXPECT_LT(s.frames[i - 1].frame, s.frames[i].frame);
    }
    most = std::max(most, s.frames[i].people.size());
    for (const Detection& d : s.frames[i].people) EXPECT_EQ(d.track, -1);
  }
  EXPECT_EQ(most, 12u);
  EXPECT_FALSE(s.extent.isEmpty());
}

}  // namespace
}  // namespace plcr
