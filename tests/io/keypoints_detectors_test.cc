// Tests of the detector layouts and formats of io/keypoints_detectors.h and
// of HALPE_26 in OpenPose JSON: a plcr-18 pose's 2D (synthetic ground truth)
// written in each layout and format, read back and compared joint by joint;
// auto-detection; malformed inputs give errors naming the file and field.
// The small fixtures of tests/data/keypoints/detectors are made from the
// documented layouts (README there).
#include "io/keypoints.h"
#include "io/keypoints_detectors.h"
#include "io/mapping_file.h"

#include "util/error.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "../common/expect_error.h"
#include "../common/test_util.h"

namespace plcr {
namespace {

using Json = nlohmann::json;
const std::string kFixtures = test::TestData("keypoints/detectors");

using test::WriteText;

using test::ExpectError;

// A plcr-18 pose in pixels (x right, y down), a person of about 400 px in a
// 640 x 480 image, moved by `shift`: what every layout below is made from.
// waist is the midpoint of the hips, neck of the shoulders, as the layouts
// without those keypoints make them.
std::array<Eigen::Vector2d, kNumJoints> TruthPose(double shift = 0) {
  std::array<Eigen::Vector2d, kNumJoints> j;
  j[kRShoulder] = {290, 150}, j[kLShoulder] = {350, 152};
  j[kRElbow] = {270, 210}, j[kLElbow] = {372, 208};
  j[kRWrist] = {262, 262}, j[kLWrist] = {381, 259};
  j[kRHip] = {300, 270}, j[kLHip] = {340, 271};
  j[kRKnee] = {297, 350}, j[kLKnee] = {345, 352};
  j[kRAnkle] = {295, 430}, j[kLAnkle] = {349, 431};
  j[kWaist] = 0.5 * (j[kRHip] + j[kLHip]);
  j[kNeck] = 0.5 * (j[kRShoulder] + j[kLShoulder]);
  j[kSpine] = {320.5, 230}, j[kChest] = {320.5, 190};
  j[kHead] = {321, 115}, j[kHeadTop] = {321, 100};
  for (auto& p : j) p.x() += shift;
  return j;
}

// The keypoints of a layout (x, y, c per keypoint) made from a pose: eyes and
// ears either side of head_top and head (their midpoints), the rest direct;
// keypoints plcr does not use at odd places, so that a wrong table shows.
std::vector<std::array<double, 3>> LayoutKeypoints(KeypointLayout layout,
                                                   const std::array<Eigen::Vector2d, kNumJoints>& j) {
  std::vector<std::array<double, 3>> k(KeypointLayoutSize(layout));
  for (size_t i = 0; i < k.size(); ++i) k[i] = {7.0 + i, 3.0 + 2 * i, 0.9};  // unused keypoints
  auto set = [&](int i, const Eigen::Vector2d& p) { k[i] = {p.x(), p.y(), 0.9}; };
  const Eigen::Vector2d d(9, 0);
  if (layout == KeypointLayout::kH36m17) {
    const int order[] = {kWaist, kRHip,    kRKnee,     kRAnkle, kLHip,   kLKnee,     kLAnkle, kSpine, kNeck,
                         kHead,  kHeadTop, kLShoulder, kLElbow, kLWrist, kRShoulder, kRElbow, kRWrist};
    for (int i = 0; i < 17; ++i) set(i, j[order[i]]);
    return k;
  }
  if (layout == KeypointLayout::kMediapipe33) {
    set(2, j[kHeadTop] + d), set(5, j[kHeadTop] - d), set(7, j[kHead] + d), set(8, j[kHead] - d);
    set(11, j[kLShoulder]), set(12, j[kRShoulder]), set(13, j[kLElbow]), set(14, j[kRElbow]);
    set(15, j[kLWrist]), set(16, j[kRWrist]), set(23, j[kLHip]), set(24, j[kRHip]);
    set(25, j[kLKnee]), set(26, j[kRKnee]), set(27, j[kLAnkle]), set(28, j[kRAnkle]);
    return k;
  }
  // COCO-17 and the layouts that start with it (HALPE_26, COCO-WholeBody).
  set(1, j[kHeadTop] + d), set(2, j[kHeadTop] - d), set(3, j[kHead] + d), set(4, j[kHead] - d);
  const int body[] = {kLShoulder, kRShoulder, kLElbow, kRElbow, kLWrist, kRWrist,
                      kLHip,      kRHip,      kLKnee,  kRKnee,  kLAnkle, kRAnkle};
  for (int i = 0; i < 12; ++i) set(5 + i, j[body[i]]);
  if (layout == KeypointLayout::kHalpe26) set(18, j[kNeck]), set(19, j[kWaist]);
  return k;
}

// Every joint the layout gives matches the pose; spine and chest only for H36M.
void ExpectPose(const Observation& o, KeypointLayout layout, const std::array<Eigen::Vector2d, kNumJoints>& truth,
                double tolerance_px) {
  for (int l = 0; l < kNumJoints; ++l) {
    Eigen::Vector2d expected = truth[l];
    if (l == kChest && layout == KeypointLayout::kH36m17)
      expected = truth[kSpine] + 0.3444 * (truth[kNeck] - truth[kSpine]);
    if ((l == kSpine || l == kChest) && layout != KeypointLayout::kH36m17) {
      EXPECT_EQ(o.weights[l], 0) << KeypointLayoutName(layout) << " " << JointName(l);
      continue;
    }
    EXPECT_NEAR(o.weights[l], 0.9, 1e-9) << KeypointLayoutName(layout) << " " << JointName(l);
    EXPECT_NEAR(o.keypoints_in_image(0, l), expected.x(), tolerance_px)
        << KeypointLayoutName(layout) << " " << JointName(l);
    EXPECT_NEAR(o.keypoints_in_image(1, l), expected.y(), tolerance_px)
        << KeypointLayoutName(layout) << " " << JointName(l);
  }
}

std::vector<double> Flat(const std::vector<std::array<double, 3>>& k) {
  std::vector<double> v;
  for (const auto& p : k) v.insert(v.end(), p.begin(), p.end());
  return v;
}

TEST(DetectorLayouts, NamesSizesAndTables) {
  for (KeypointLayout l : {KeypointLayout::kHalpe26, KeypointLayout::kWholeBody133, KeypointLayout::kH36m17,
                           KeypointLayout::kMediapipe33}) {
    EXPECT_EQ(KeypointLayoutFromName(KeypointLayoutName(l)), l);
    const std::vector<double> xyc = Flat(LayoutKeypoints(l, TruthPose()));
    ExpectPose(MapKeypoints(l, xyc.data(), KeypointLayoutSize(l), 0.05), l, TruthPose(), 1e-9);
  }
  EXPECT_EQ(KeypointLayoutSize(KeypointLayout::kHalpe26), 26);
  EXPECT_EQ(KeypointLayoutSize(KeypointLayout::kWholeBody133), 133);
  EXPECT_EQ(KeypointLayoutSize(KeypointLayout::kMediapipe33), 33);
  for (const char* f : {"mmpose", "mediapipe", "yolo"}) EXPECT_EQ(KeypointFormatName(*KeypointFormatFromName(f)), f);
  EXPECT_TRUE(KeypointFormatIsNormalized(KeypointFormat::kYolo));
  EXPECT_FALSE(KeypointFormatIsNormalized(KeypointFormat::kMmpose));
  EXPECT_FALSE(KeypointLayoutFromName("halpe136"));
}

TEST(DetectorLayouts, Halpe26UsesItsNeckAndHipOnlyWhenAShoulderOrHipIsMissing) {
  std::vector<std::array<double, 3>> k = LayoutKeypoints(KeypointLayout::kHalpe26, TruthPose());
  k[18] = {500, 140, 0.8};  // Halpe's own neck, elsewhere than the shoulders' midpoint
  std::vector<double> xyc = Flat(k);
  Observation o = MapKeypoints(KeypointLayout::kHalpe26, xyc.data(), 26, 0.05);
  EXPECT_DOUBLE_EQ(o.keypoints_in_image(0, kNeck), TruthPose()[kNeck].x());
  k[5][2] = 0;  // left shoulder missing
  xyc = Flat(k);
  o = MapKeypoints(KeypointLayout::kHalpe26, xyc.data(), 26, 0.05);
  EXPECT_DOUBLE_EQ(o.keypoints_in_image(0, kNeck), 500);
  EXPECT_DOUBLE_EQ(o.weights[kNeck], 0.8);
}

TEST(DetectorLayouts, BorrowedMappings) {
  EXPECT_EQ(BorrowedMappingLayout("halpe26"), "coco17");
  EXPECT_EQ(BorrowedMappingLayout("mediapipe33"), "coco17");
  EXPECT_EQ(BorrowedMappingLayout("h36m17"), "");
  EXPECT_EQ(BundledMappingPath("halpe26"), BundledMappingPath("coco17"));
  EXPECT_FALSE(BundledMappingPath("coco17").empty());
  EXPECT_EQ(BundledMappingPath("h36m17"), "");
  std::string used;
  EXPECT_TRUE(ResolveKeypointMapping("auto", "wholebody133", &used));
  EXPECT_EQ(used, BundledMappingPath("coco17"));
  EXPECT_FALSE(ResolveKeypointMapping("auto", "h36m17", &used));
}

// ---- HALPE_26 in OpenPose JSON ------------------------------------------

std::string OpenPoseFrame(const std::vector<std::array<double, 3>>& k) {
  return Json{{"version", 1.3}, {"people", {{{"person_id", {-1}}, {"pose_keypoints_2d", Flat(k)}}}}}.dump();
}

TEST(Halpe26, OpenPoseFolderAsSports2DNamesItRoundTrips) {
  test::TempDir dir;
  for (int f = 0; f < 3; ++f)
    WriteText(dir / fmt::format("clip_{:06d}.json", f),
              OpenPoseFrame(LayoutKeypoints(KeypointLayout::kHalpe26, TruthPose(f))));
  WriteText(dir / "notes.json", "not read: no number");
  const KeypointSequence s = ReadKeypoints(dir.path().string(), KeypointFormat::kAuto, {});
  EXPECT_EQ(s.format, KeypointFormat::kOpenPose);
  EXPECT_EQ(s.layout, KeypointLayout::kHalpe26);
  ASSERT_EQ(s.frames.size(), 3u);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(s.frames[f].frame, f);
    ASSERT_EQ(s.frames[f].people.size(), 1u);
    ExpectPose(s.frames[f].people[0].observation, KeypointLayout::kHalpe26, TruthPose(f), 1e-9);
  }
}

TEST(Halpe26, TheFixtureAndItsErrors) {
  const KeypointSequence s = ReadOpenPoseFolder(kFixtures + "/halpe26_openpose", {});
  EXPECT_EQ(s.layout, KeypointLayout::kHalpe26);
  EXPECT_EQ(s.NumDetections(), 2);
  test::TempDir dir;
  std::vector<std::array<double, 3>> k = LayoutKeypoints(KeypointLayout::kHalpe26, TruthPose());
  WriteText(dir / "a_000000000000_keypoints.json", OpenPoseFrame(k));
  WriteText(dir / "a_000000000001_keypoints.json",
            OpenPoseFrame(LayoutKeypoints(KeypointLayout::kCoco17, TruthPose())));
  ExpectError([&] { ReadOpenPoseFolder(dir.path().string(), {}); },
              {"a_000000000001_keypoints.json", "people[0].pose_keypoints_2d has 51 numbers", "78 (HALPE_26)"});
  KeypointReadOptions h36m;
  h36m.layout = KeypointLayout::kH36m17;
  std::filesystem::remove(dir / "a_000000000001_keypoints.json");
  ExpectError([&] { ReadKeypoints(dir.path().string(), KeypointFormat::kAuto, h36m); },
              {"halpe26", "not the h36m17 asked for"});
}

// ---- MMPose ------------------------------------------------------------

Json MmposeInstance(KeypointLayout layout, double shift) {
  Json points = Json::array(), scores = Json::array();
  for (const auto& p : LayoutKeypoints(layout, TruthPose(shift))) {
    points.push_back({p[0], p[1]});
    scores.push_back(p[2]);
  }
  return {{"keypoints", points}, {"keypoint_scores", scores}, {"bbox", {{1, 2, 3, 4}}}, {"bbox_score", 0.97}};
}

TEST(Mmpose, EveryLayoutAndFileFormRoundTrips) {
  test::TempDir dir;
  KeypointReadOptions coco;
  coco.layout = KeypointLayout::kCoco17;
  for (KeypointLayout layout : {KeypointLayout::kHalpe26, KeypointLayout::kWholeBody133, KeypointLayout::kCoco17}) {
    // The inferencer's per-image files, in a folder.
    const std::string folder = dir / std::string(KeypointLayoutName(layout));
    std::filesystem::create_directories(folder);
    for (int f = 0; f < 2; ++f)
      WriteText(folder + fmt::format("/frame_{:04d}.json", f + 5), Json::array({MmposeInstance(layout, f)}).dump(2));
    const KeypointSequence s =
        ReadKeypoints(folder, KeypointFormat::kAuto, coco.layout == layout ? coco : KeypointReadOptions());
    EXPECT_EQ(s.format, KeypointFormat::kMmpose);
    EXPECT_EQ(s.layout, layout);
    ASSERT_EQ(s.frames.size(), 2u);
    EXPECT_EQ(s.frames[0].frame, 5);
    ExpectPose(s.frames[1].people.at(0).observation, layout, TruthPose(1), 1e-9);
  }
  // A video's file: frames with frame_id.
  Json video = Json::array();
  for (int f = 0; f < 3; ++f)
    video.push_back({{"frame_id", f}, {"instances", {MmposeInstance(KeypointLayout::kHalpe26, f)}}});
  WriteText(dir / "video.json", video.dump());
  KeypointSequence s = ReadKeypoints(dir / "video.json", KeypointFormat::kAuto, {});
  EXPECT_EQ(s.format, KeypointFormat::kMmpose);
  ASSERT_EQ(s.frames.size(), 3u);
  ExpectPose(s.frames[2].people.at(0).observation, KeypointLayout::kHalpe26, TruthPose(2), 1e-9);
  // The demos' file: meta_info says Human3.6M.
  Json demo = {{"meta_info", {{"dataset_name", "h36m"}, {"keypoint_id2name", {{"0", "root"}}}}},
               {"instance_info", {{{"frame_id", 0}, {"instances", {MmposeInstance(KeypointLayout::kH36m17, 0)}}}}}};
  WriteText(dir / "demo.json", demo.dump());
  s = ReadKeypoints(dir / "demo.json", KeypointFormat::kAuto, {});
  EXPECT_EQ(s.layout, KeypointLayout::kH36m17);
  ExpectPose(s.frames.at(0).people.at(0).observation, KeypointLayout::kH36m17, TruthPose(), 1e-9);
  // The inferencer's result dict, one image.
  WriteText(dir / "result_42.json", Json{{"predictions", {{MmposeInstance(KeypointLayout::kHalpe26, 0)}}}}.dump());
  s = ReadKeypoints(dir / "result_42.json", KeypointFormat::kMmpose, {});
  EXPECT_EQ(s.frames.at(0).frame, 42);
  EXPECT_EQ(s.layout, KeypointLayout::kHalpe26);
}

TEST(Mmpose, SeventeenKeypointsNeedMetaInfoOrTheOptionAndTheyMustAgree) {
  const std::string per_image = Json::array({MmposeInstance(KeypointLayout::kCoco17, 0)}).dump();
  ExpectError([&] { ParseMmpose(per_image, "f.json", 0, {}); },
              {"f.json", "[0].keypoints has 17 keypoints: COCO-17 or Human3.6M-17?", "read.layout coco17 or h36m17"});
  KeypointReadOptions h36m;
  h36m.layout = KeypointLayout::kH36m17;
  EXPECT_EQ(ParseMmpose(per_image, "f.json", 0, h36m).layout, KeypointLayout::kH36m17);
  const std::string coco_meta =
      Json{{"meta_info", {{"dataset_name", "coco"}}}, {"instance_info", Json::array()}}.dump();
  EXPECT_EQ(ParseMmpose(coco_meta, "m.json", 0, {}).layout, KeypointLayout::kCoco17);
  ExpectError([&] { ParseMmpose(coco_meta, "m.json", 0, h36m); },
              {"m.json", "meta_info.dataset_name \"coco\" says coco17", "h36m17"});
}

TEST(Mmpose, MalformedInputsNameTheField) {
  KeypointReadOptions coco;
  coco.layout = KeypointLayout::kCoco17;
  Json bad = Json::array({MmposeInstance(KeypointLayout::kCoco17, 0)});
  bad[0]["keypoints"][3] = {1, 2, 3};
  ExpectError([&] { ParseMmpose(bad.dump(), "b.json", 0, coco); }, {"b.json", "[0].keypoints[3]: expected [x, y]"});
  bad = Json::array({MmposeInstance(KeypointLayout::kCoco17, 0)});
  bad[0]["keypoint_scores"].erase(0);
  ExpectError([&] { ParseMmpose(bad.dump(), "b.json", 0, coco); }, {"[0].keypoint_scores has 16 numbers for 17"});
  bad = Json::array({MmposeInstance(KeypointLayout::kCoco17, 0)});
  bad[0]["keypoint_scores"][2] = -0.5;
  ExpectError([&] { ParseMmpose(bad.dump(), "b.json", 0, coco); },
              {"[0].keypoint_scores[2]: confidence -0.5 is negative"});
  bad = Json::array({MmposeInstance(KeypointLayout::kHalpe26, 0)});
  bad[0]["keypoints"].erase(0);
  bad[0]["keypoint_scores"].erase(0);
  ExpectError([&] { ParseMmpose(bad.dump(), "b.json", 0, {}); }, {"[0].keypoints has 25 keypoints, expected 17"});
  ExpectError([&] { ParseMmpose(R"([{"frame_id": -1, "instances": []}])", "v.json", 0, {}); },
              {"v.json", "[0].frame_id: expected a frame number"});
  ExpectError([&] { ParseMmpose(R"({"visualization": []})", "v.json", 0, {}); },
              {"v.json", "no instance_info, predictions or instances"});
  ExpectError([&] { ParseMmpose(R"({"predictions": [[], []]})", "p.json", 0, {}); },
              {"p.json", "predictions has 2 images"});
  Json mixed = Json::array({{{"frame_id", 0}, {"instances", {MmposeInstance(KeypointLayout::kHalpe26, 0)}}},
                            {{"frame_id", 1}, {"instances", {MmposeInstance(KeypointLayout::kWholeBody133, 0)}}}});
  ExpectError([&] { ParseMmpose(mixed.dump(), "v.json", 0, {}); },
              {"[1].instances[0].keypoints is wholebody133", "one layout per sequence"});
}

// ---- YOLO ------------------------------------------------------------------

// One YOLO pose label line of a pose in a W x H image, with what follows the keypoints.
std::string YoloLine(const std::array<Eigen::Vector2d, kNumJoints>& pose, double w, double h, bool visibility,
                     const std::string& tail = "") {
  std::string s = "0 0.5 0.5 0.3 0.8";
  for (const auto& p : LayoutKeypoints(KeypointLayout::kCoco17, pose)) {
    s += fmt::format(" {:g} {:g}", p[0] / w, p[1] / h);
    if (visibility) s += fmt::format(" {:g}", p[2]);
  }
  return s + tail + "\n";
}

KeypointReadOptions Sized(int w, int h) {
  KeypointReadOptions o;
  o.image_width = w;
  o.image_height = h;
  return o;
}

TEST(Yolo, LabelFoldersRoundTripWithTheirOptionalColumns) {
  test::TempDir dir;
  // Ultralytics numbers a video's label files from 1: clip_1.txt is frame 0.
  for (int f = 1; f <= 3; ++f)
    WriteText(dir / fmt::format("clip_{}.txt", f),
              YoloLine(TruthPose(f), 640, 480, true) + YoloLine(TruthPose(f + 100), 640, 480, true));
  WriteText(dir / "clip_5.txt", "");  // a frame without people
  KeypointSequence s = ReadKeypoints(dir.path().string(), KeypointFormat::kAuto, Sized(640, 480));
  EXPECT_EQ(s.format, KeypointFormat::kYolo);
  EXPECT_EQ(s.layout, KeypointLayout::kCoco17);
  EXPECT_FALSE(s.tracked);
  ASSERT_EQ(s.frames.size(), 4u);
  EXPECT_EQ(s.frames[0].frame, 0);
  EXPECT_EQ(s.frames[3].frame, 4);
  EXPECT_TRUE(s.frames[3].people.empty());
  ExpectPose(s.frames[1].people.at(1).observation, KeypointLayout::kCoco17, TruthPose(102), 1e-3);  // %g: 6 digits
  // Track ids (one trailing whole number >= 1 on every line), then confidence + id.
  const std::string ids = dir / "ids";
  std::filesystem::create_directories(ids);
  WriteText(ids + "/v_1.txt",
            YoloLine(TruthPose(), 640, 480, true, " 3") + YoloLine(TruthPose(50), 640, 480, true, " 7"));
  WriteText(ids + "/v_2.txt", YoloLine(TruthPose(), 640, 480, true, " 0.91 3"));
  s = ReadYoloLabels(ids, Sized(640, 480));
  EXPECT_TRUE(s.tracked);
  EXPECT_EQ(s.frames[0].people[1].track, 7);
  EXPECT_EQ(s.frames[1].people[0].track, 3);
  // One trailing fraction: a box confidence; no visibility: every keypoint observed (confidence 1).
  s = ParseYoloLabels(YoloLine(TruthPose(), 640, 480, false, " 0.88"), "x_1.txt", 0, Sized(640, 480));
  EXPECT_FALSE(s.tracked);
  EXPECT_DOUBLE_EQ(s.frames[0].people[0].observation.weights[kRKnee], 1);
}

TEST(Yolo, NeedsTheImageSizeAndNamesTheLineOfAnError) {
  test::TempDir dir;
  WriteText(dir / "c_1.txt", YoloLine(TruthPose(), 640, 480, true));
  ExpectError([&] { ReadKeypoints(dir.path().string(), KeypointFormat::kAuto, {}); },
              {dir.path().string(), "yolo keypoints are fractions of the image", "read.image_size WxH"});
  const KeypointReadOptions o = Sized(640, 480);
  ExpectError([&] { ParseYoloLabels("0 0.5 0.5 0.1\n", "c_1.txt", 0, o); }, {"c_1.txt:1", "4 numbers, expected"});
  const std::string line = YoloLine(TruthPose(), 640, 480, true);
  ExpectError([&] { ParseYoloLabels("\n" + line.substr(0, line.size() - 5) + " abc\n", "c_1.txt", 0, o); },
              {"c_1.txt:2", "expected a number, got 'abc'"});
  ExpectError([&] { ParseYoloLabels("2" + line.substr(1), "c_1.txt", 0, o); }, {"c_1.txt:1", "class 2"});
  ExpectError([&] { ParseYoloLabels(YoloLine(TruthPose(), 640, 480, true, " 0.9 -4"), "c_1.txt", 0, o); },
              {"c_1.txt:1", "track id -4"});
  ExpectError(
      [&] {
        ParseYoloLabels(YoloLine(TruthPose(), 640, 480, true, " 5") + YoloLine(TruthPose(9), 640, 480, true, " 5"),
                        "c_1.txt", 0, o);
      },
      {"c_1.txt:2", "track id 5 is already in frame 0 (c_1.txt:1)"});
  ExpectError([&] { ParseYoloLabels(YoloLine(TruthPose(), 6.4, 4.8, true), "c_1.txt", 0, o); },
              {"c_1.txt:1", "keypoint 1 x", "not a fraction of the image"});
  WriteText(dir / "c_0.txt", line);
  ExpectError([&] { ReadYoloLabels(dir.path().string(), o); },
              {"c_0.txt", "makes frame -1", "Ultralytics numbers a video's frames"});
}

// ---- MediaPipe ------------------------------------------------------------

Json Landmarks(const std::array<Eigen::Vector2d, kNumJoints>& pose, double w, double h) {
  Json list = Json::array();
  for (const auto& p : LayoutKeypoints(KeypointLayout::kMediapipe33, pose))
    list.push_back({{"x", p[0] / w}, {"y", p[1] / h}, {"z", -0.1}, {"visibility", p[2]}});
  return list;
}

TEST(Mediapipe, JsonFormsAndTheLongCsvRoundTrip) {
  test::TempDir dir;
  const KeypointReadOptions o = Sized(1280, 720);
  // A folder of per-frame legacy files ({"landmark": [...]}).
  const std::string folder = dir / "frames";
  std::filesystem::create_directories(folder);
  for (int f = 0; f < 2; ++f)
    WriteText(folder + fmt::format("/frame_{:05d}.json", f),
              Json{{"landmark", Landmarks(TruthPose(f), 1280, 720)}}.dump());
  KeypointSequence s = ReadKeypoints(folder, KeypointFormat::kAuto, o);
  EXPECT_EQ(s.format, KeypointFormat::kMediapipe);
  EXPECT_EQ(s.layout, KeypointLayout::kMediapipe33);
  ASSERT_EQ(s.frames.size(), 2u);
  ExpectPose(s.frames[1].people.at(0).observation, KeypointLayout::kMediapipe33, TruthPose(1), 1e-6);
  // One file of Tasks API frames: two people, "frame" given.
  Json frames = Json::array();
  for (int f = 0; f < 2; ++f)
    frames.push_back({{"frame", 10 + f},
                      {"pose_landmarks", {Landmarks(TruthPose(f), 1280, 720), Landmarks(TruthPose(300), 1280, 720)}}});
  WriteText(dir / "all.json", frames.dump());
  s = ReadKeypoints(dir / "all.json", KeypointFormat::kAuto, o);
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[1].frame, 11);
  ASSERT_EQ(s.frames[1].people.size(), 2u);
  ExpectPose(s.frames[1].people[1].observation, KeypointLayout::kMediapipe33, TruthPose(300), 1e-6);
  // The long CSV, landmarks by name and by index.
  std::string csv = "frame,person,landmark,x,y,z,visibility\n";
  const auto k = LayoutKeypoints(KeypointLayout::kMediapipe33, TruthPose(4));
  for (int i = 0; i < 33; ++i)
    csv += fmt::format("3,0,{},{:.9g},{:.9g},0.1,{}\n", i == 11 ? "left_shoulder" : std::to_string(i), k[i][0] / 1280,
                       k[i][1] / 720, k[i][2]);
  WriteText(dir / "mp.csv", csv);
  s = ReadKeypoints(dir / "mp.csv", KeypointFormat::kAuto, o);
  EXPECT_EQ(s.format, KeypointFormat::kMediapipe);
  ASSERT_EQ(s.frames.size(), 1u);
  EXPECT_EQ(s.frames[0].frame, 3);
  ExpectPose(s.frames[0].people.at(0).observation, KeypointLayout::kMediapipe33, TruthPose(4), 1e-5);
}

TEST(Mediapipe, ProtobufLeavesZerosOutPresenceLowersAndErrorsNameTheField) {
  const KeypointReadOptions o = Sized(100, 100);
  Json landmarks = Landmarks(TruthPose(), 640, 480);
  landmarks[12].erase("visibility");  // 0: right shoulder missing
  landmarks[11]["presence"] = 0.3;    // left shoulder: the lower of 0.9 and 0.3
  KeypointSequence s = ParseMediapipeJson(Json{{"landmark", landmarks}}.dump(), "one.json", 7, o);
  EXPECT_EQ(s.frames.at(0).frame, 7);
  const Observation& obs = s.frames[0].people.at(0).observation;
  EXPECT_EQ(obs.weights[kRShoulder], 0);
  EXPECT_DOUBLE_EQ(obs.weights[kLShoulder], 0.3);
  Json bad = landmarks;
  bad.erase(3);
  ExpectError(
      [&] {
        ParseMediapipeJson(Json{{"landmark", bad}}.dump(), "b.json", 0, o);
      },
      {"b.json", "landmark has 32 landmarks, expected 33"});
  bad = landmarks;
  bad[5]["x"] = "0.5";
  ExpectError(
      [&] {
        ParseMediapipeJson(Json{{"pose_landmarks", {bad}}}.dump(), "b.json", 0, o);
      },
      {"b.json", "pose_landmarks[0][5].x: expected a number"});
  ExpectError(
      [&] {
        ParseMediapipeJson(Json{{"landmark", landmarks}}.dump(), "b.json", 0, {});
      },
      {"b.json", "mediapipe keypoints are fractions of the image"});
  ExpectError([&] { ParseMediapipeCsv("frame,landmark,x,y,visibility\n0,left_toe,0.1,0.2,0.9\n", "m.csv", o); },
              {"m.csv:2", "column 'landmark': 'left_toe'"});
  ExpectError([&] { ParseMediapipeCsv("frame,landmark,x,y\n", "m.csv", o); }, {"m.csv:1", "no 'visibility' column"});
  ExpectError(
      [&] { ParseMediapipeCsv("frame,landmark,x,y,visibility\n0,1,0.1,0.2,0.9\n0,1,0.1,0.2,0.9\n", "m.csv", o); },
      {"m.csv:3", "landmark left_eye_inner of frame 0 person 0 appears twice"});
}

// ---- Auto-detection ----------------------------------------------------------

TEST(DetectorFormats, AutoDetectionOfTheFixturesAndWhatItRefuses) {
  const KeypointReadOptions o = Sized(640, 480);
  EXPECT_EQ(DetectKeypointFormat(kFixtures + "/halpe26_openpose", KeypointFormat::kAuto), KeypointFormat::kOpenPose);
  EXPECT_EQ(DetectKeypointFormat(kFixtures + "/mmpose_video.json", KeypointFormat::kAuto), KeypointFormat::kMmpose);
  EXPECT_EQ(DetectKeypointFormat(kFixtures + "/mmpose_images", KeypointFormat::kAuto), KeypointFormat::kMmpose);
  EXPECT_EQ(DetectKeypointFormat(kFixtures + "/yolo_labels", KeypointFormat::kAuto), KeypointFormat::kYolo);
  EXPECT_EQ(DetectKeypointFormat(kFixtures + "/mediapipe.json", KeypointFormat::kAuto), KeypointFormat::kMediapipe);
  EXPECT_EQ(DetectKeypointFormat(kFixtures + "/mediapipe.csv", KeypointFormat::kAuto), KeypointFormat::kMediapipe);
  EXPECT_EQ(DetectKeypointFormat(test::TestData("keypoints/coco17_tracked.json"), KeypointFormat::kAuto),
            KeypointFormat::kCoco);
  EXPECT_EQ(ReadKeypoints(kFixtures + "/mmpose_video.json", KeypointFormat::kAuto, {}).layout,
            KeypointLayout::kHalpe26);
  EXPECT_EQ(ReadKeypoints(kFixtures + "/mmpose_images", KeypointFormat::kAuto, {}).layout,
            KeypointLayout::kWholeBody133);
  EXPECT_EQ(ReadKeypoints(kFixtures + "/yolo_labels", KeypointFormat::kAuto, o).NumDetections(), 2);
  EXPECT_EQ(ReadKeypoints(kFixtures + "/mediapipe.json", KeypointFormat::kAuto, o).NumDetections(), 2);
  EXPECT_EQ(ReadKeypoints(kFixtures + "/mediapipe.csv", KeypointFormat::kAuto, o).NumDetections(), 1);
  test::TempDir dir;
  WriteText(dir / "a_1.txt", "");
  WriteText(dir / "a_2.json", "[]");
  ExpectError([&] { DetectKeypointFormat(dir.path().string(), KeypointFormat::kAuto); },
              {"numbered .json files", ".txt files", "cannot tell the keypoint format"});
  WriteText(dir / "x.json", R"({"something": 1})");
  ExpectError([&] { ReadKeypoints(dir / "x.json", KeypointFormat::kAuto, {}); },
              {"x.json", "expected a JSON array of COCO results, MMPose predictions, MediaPipe landmarks"});
  const std::string other = dir / "other";
  std::filesystem::create_directories(other);
  WriteText(other + "/f_1.json", R"({"something": 1})");
  ExpectError([&] { ReadKeypoints(other, KeypointFormat::kAuto, {}); },
              {"f_1.json", "cannot tell the keypoint format"});
}

}  // namespace
}  // namespace plcr
