// plcr video on each detector format of docs/formats.md, through the
// executable: the bundled sample's BODY_25 keypoints (the first kFrames
// frames) written as HALPE_26 OpenPose JSON, MMPose (COCO-17, Human3.6M-17),
// YOLO labels and MediaPipe landmarks, read with --format auto; the mean
// reprojection error of summary.json must be that of the same keypoints read
// as COCO-17 (the layouts that share its torso and head, and its mapping) or
// BODY_25 (Human3.6M-17, without a mapping).
#include "../common/test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr int kFrames = 30;
constexpr int kWidth = 640, kHeight = 480;  // the sample's images (samples/cmu_13_30/camera.json)

using Points = std::vector<std::array<double, 3>>;  // x, y, confidence

// The sample's BODY_25 keypoints, one person a frame.
std::vector<Points> SampleBody25() {
  std::vector<Points> frames;
  for (int f = 0; f < kFrames; ++f) {
    const Json j = Json::parse(
        test::ReadFile(fmt::format("{}/samples/cmu_13_30/openpose/synth_{:012d}_keypoints.json", PLCR_SOURCE_DIR, f)));
    const std::vector<double> v = j["people"][0]["pose_keypoints_2d"].get<std::vector<double>>();
    Points p(25);
    for (int k = 0; k < 25; ++k) p[k] = {v[3 * k], v[3 * k + 1], v[3 * k + 2]};
    frames.push_back(p);
  }
  return frames;
}

// BODY_25 index of each COCO-17 keypoint.
constexpr int kCocoFromBody25[17] = {0, 16, 15, 18, 17, 5, 2, 6, 3, 7, 4, 12, 9, 13, 10, 14, 11};

Points Coco17(const Points& b) {
  Points p;
  for (int k : kCocoFromBody25) p.push_back(b[k]);
  return p;
}

// HALPE_26: COCO-17, head (the nose here), neck, hip, the feet.
Points Halpe26(const Points& b) {
  Points p = Coco17(b);
  for (int k : {0, 1, 8, 19, 22, 20, 23, 21, 24}) p.push_back(b[k]);
  return p;
}

// Human3.6M-17 as BODY_25's joints: root = MidHip, thorax = Neck, neck_base =
// the ears' midpoint, head = the eyes' midpoint; no spine (score 0).
Points H36m17(const Points& b) {
  auto mid = [&](int i, int j) -> std::array<double, 3> {
    if (b[i][2] == 0 || b[j][2] == 0) return {0, 0, 0};
    return {(b[i][0] + b[j][0]) / 2, (b[i][1] + b[j][1]) / 2, std::min(b[i][2], b[j][2])};
  };
  return {b[8],        b[9],        b[10], b[11], b[12], b[13], b[14], {0, 0, 0}, b[1],
          mid(17, 18), mid(15, 16), b[5],  b[6],  b[7],  b[2],  b[3],  b[4]};
}

Json MmposeInstance(const Points& p) {
  Json points = Json::array(), scores = Json::array();
  for (const auto& k : p) {
    points.push_back({k[0], k[1]});
    scores.push_back(k[2]);
  }
  return {{"keypoints", points}, {"keypoint_scores", scores}};
}

// MediaPipe's 33 landmarks from COCO-17's (the rest unseen).
Json Mediapipe33(const Points& coco) {
  Json lm = Json::array();
  for (int i = 0; i < 33; ++i) lm.push_back({{"x", 0.5}, {"y", 0.5}, {"z", 0}, {"visibility", 0}});
  const int from[][2] = {{2, 1},  {5, 2},   {7, 3},   {8, 4},   {11, 5},  {12, 6},  {13, 7},  {14, 8},
                         {15, 9}, {16, 10}, {23, 11}, {24, 12}, {25, 13}, {26, 14}, {27, 15}, {28, 16}};
  for (const auto& [m, c] : from)
    lm[m] = {{"x", coco[c][0] / kWidth}, {"y", coco[c][1] / kHeight}, {"z", 0}, {"visibility", coco[c][2]}};
  return lm;
}

void Write(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

class DetectorFormats : public ::testing::Test {
 protected:
  // Runs plcr video on keypoints (and options); the mean over tracks of their
  // mean reprojection error, and the format and layout summary.json says.
  struct Run {
    double error_px = 0;
    std::string format, layout;
  };
  Run Video(const std::string& keypoints, const std::string& options, const std::string& name) {
    const std::string out = dir_ / ("out_" + name);
    const test::CommandResult r =
        test::RunPlcr("video -q -k " + keypoints + " --no-video --no-bvh --threads 1 --out " + out + " " + options);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const Json s = Json::parse(test::ReadFile(out + "/summary.json"));
    Run run;
    int n = 0;
    for (const auto& [id, track] : s["tracks"].items()) {
      run.error_px += track["mean_reprojection_error_px"].get<double>();
      ++n;
    }
    EXPECT_GT(n, 0) << name;
    run.error_px /= std::max(n, 1);
    run.format = s["options"]["format"].get<std::string>();
    run.layout = s["options"]["layout"].get<std::string>();
    return run;
  }
  static void ExpectClose(const Run& run, const Run& reference, const std::string& format, const std::string& layout) {
    EXPECT_EQ(run.format, format);
    EXPECT_EQ(run.layout, layout);
    EXPECT_GT(run.error_px, 0);
    EXPECT_NEAR(run.error_px, reference.error_px, 0.01 * reference.error_px + 0.02) << format << " " << layout;
  }
  test::TempDir dir_;
  std::vector<Points> body25_ = SampleBody25();
};

TEST_F(DetectorFormats, EachLayoutReprojectsAsTheSameKeypointsReadAsCocoOrBody25) {
  // The references: COCO-17 results, and BODY_25 without a mapping.
  Json coco = Json::array();
  for (int f = 0; f < kFrames; ++f) {
    std::vector<double> flat;
    for (const auto& k : Coco17(body25_[f])) flat.insert(flat.end(), k.begin(), k.end());
    coco.push_back(
        {{"image_id", fmt::format("frame_{:06d}.png", f)}, {"category_id", 1}, {"keypoints", flat}, {"score", 1}});
  }
  Write(dir_ / "coco.json", coco.dump());
  const Run coco_run = Video(dir_ / "coco.json", "", "coco");
  const std::string body25_dir = std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30/openpose";
  Write(dir_ / "body25/keep", "");
  for (int f = 0; f < kFrames; ++f)
    fs::copy_file(fmt::format("{}/synth_{:012d}_keypoints.json", body25_dir, f),
                  dir_ / fmt::format("body25/synth_{:012d}_keypoints.json", f));
  const Run body25_run = Video(dir_ / "body25", "--mapping none", "body25");

  // HALPE_26, OpenPose JSON named as Sports2D names it.
  for (int f = 0; f < kFrames; ++f) {
    std::vector<double> flat;
    for (const auto& k : Halpe26(body25_[f])) flat.insert(flat.end(), k.begin(), k.end());
    Write(dir_ / fmt::format("halpe/clip_{:06d}.json", f), Json{{"people", {{{"pose_keypoints_2d", flat}}}}}.dump());
  }
  ExpectClose(Video(dir_ / "halpe", "", "halpe"), coco_run, "openpose", "halpe26");

  // MMPose: per-image COCO-17 files (17 keypoints: the layout given), and the
  // demos' Human3.6M-17 file (meta_info says so).
  Json h36m = {{"meta_info", {{"dataset_name", "h36m"}}}, {"instance_info", Json::array()}};
  for (int f = 0; f < kFrames; ++f) {
    Write(dir_ / fmt::format("mmpose/{:06d}.json", f), Json::array({MmposeInstance(Coco17(body25_[f]))}).dump());
    h36m["instance_info"].push_back({{"frame_id", f}, {"instances", {MmposeInstance(H36m17(body25_[f]))}}});
  }
  ExpectClose(Video(dir_ / "mmpose", "--keypoint-layout coco17", "mmpose"), coco_run, "mmpose", "coco17");
  Write(dir_ / "h36m.json", h36m.dump());
  ExpectClose(Video(dir_ / "h36m.json", "--mapping none", "h36m"), body25_run, "mmpose", "h36m17");

  // YOLO labels (numbered from 1) and MediaPipe landmarks: fractions of a 640 x 480 image.
  Json mediapipe = Json::array();
  for (int f = 0; f < kFrames; ++f) {
    std::string line = "0 0.5 0.5 0.4 0.9";
    for (const auto& k : Coco17(body25_[f]))
      line += fmt::format(" {:g} {:g} {:g}", k[0] / kWidth, k[1] / kHeight, k[2]);
    Write(dir_ / fmt::format("yolo/clip_{}.txt", f + 1), line + "\n");
    mediapipe.push_back({{"frame", f}, {"landmark", Mediapipe33(Coco17(body25_[f]))}});
  }
  ExpectClose(Video(dir_ / "yolo", "--image-size 640x480", "yolo"), coco_run, "yolo", "coco17");
  Write(dir_ / "mediapipe.json", mediapipe.dump());
  ExpectClose(Video(dir_ / "mediapipe.json", "--canvas 640x480", "mediapipe"), coco_run, "mediapipe", "mediapipe33");
}

TEST_F(DetectorFormats, NormalizedKeypointsTakeTheVideoSizeOrSayTheyNeedOne) {
  std::string line = "0 0.5 0.5 0.4 0.9";
  for (const auto& k : Coco17(body25_[0])) line += fmt::format(" {:g} {:g} {:g}", k[0] / kWidth, k[1] / kHeight, k[2]);
  Write(dir_ / "yolo/clip_1.txt", line + "\n");
  const test::CommandResult missing =
      test::RunPlcr("video -q -k " + (dir_ / "yolo") + " --no-video --out " + (dir_ / "o1"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("yolo keypoints are fractions of the image"), std::string::npos) << missing.output;
  EXPECT_NE(missing.output.find("--image-size"), std::string::npos) << missing.output;
  // With the video: its 640 x 480 frames.
  const test::CommandResult r =
      test::RunPlcr("video -q -k " + (dir_ / "yolo") + " --video " + PLCR_SOURCE_DIR +
                    "/samples/cmu_13_30/video.mp4 --no-video --no-bvh --out " + (dir_ / "o2"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::vector<std::string>> rows = test::ReadCsvRows(dir_ / "o2/trajectories.csv");
  EXPECT_GT(rows.size(), 1u);
  // From a pipe too (the run's own reader gives the size): the same rows.
  const test::CommandResult piped =
      test::RunShell(std::string("cat ") + PLCR_SOURCE_DIR + "/samples/cmu_13_30/video.mp4 | " + PLCR_BINARY +
                     " video -q -k " + (dir_ / "yolo") + " --video - --no-video --no-bvh --out " + (dir_ / "o4"));
  EXPECT_EQ(piped.exit_code, 0) << piped.output;
  EXPECT_EQ(test::ReadFile(dir_ / "o4/trajectories.csv"), test::ReadFile(dir_ / "o2/trajectories.csv"));
  const test::CommandResult bad = test::RunPlcr("video -k x --image-size 0x5 --out " + (dir_ / "o3"));
  EXPECT_NE(bad.output.find("--image-size"), std::string::npos) << bad.output;
  const test::CommandResult layout = test::RunPlcr("video -k x --keypoint-layout coco99 --out " + (dir_ / "o3"));
  EXPECT_NE(layout.output.find("--keypoint-layout: coco99 not in {auto,body25,"), std::string::npos) << layout.output;
}

}  // namespace
}  // namespace plcr
