// plcr video --frame world on a perspective plcr synth clip: a person
// walking from 8 m to 2 m towards a camera 1.5 m above the floor. The CSV's
// waist must come nearer by about 6 m, stand in front of the camera (z < 0)
// and above the floor, the feet near y = 0; the camera's height is estimated.
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace plcr {
namespace {

struct WorldRun {
  std::map<int, std::map<std::string, std::array<double, 3>>> joints;  // frame -> joint -> x, y, z (m)
  nlohmann::json summary;
  std::string header;
};

WorldRun RunWorld(const test::TempDir& dir, const std::string& path, const std::string& extra) {
  WorldRun run;
  const auto synth = test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") + " --stride 1 --frames 40 " +
                                   "--width 640 --height 360 --camera perspective --path " + path +
                                   " --azimuth 0 --out " + (dir / path));
  EXPECT_EQ(synth.exit_code, 0) << synth.output;
  std::ifstream camera(dir / (path + "/camera.json"));
  const double focal = nlohmann::json::parse(camera)["focal_px"];
  const auto video = test::RunPlcr("video --keypoints " + (dir / (path + "/openpose")) +
                                   " --no-video --canvas 640x360 " + "--fps 30 --quiet --focal-px " +
                                   std::to_string(focal) + " " + extra + " --out " + (dir / (path + "_out")));
  EXPECT_EQ(video.exit_code, 0) << video.output;
  std::ifstream csv(dir / (path + "_out/trajectories.csv"));
  std::getline(csv, run.header);
  std::string line;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) f.push_back(field);
    if (f.size() < 7 || f[4] == "nan") continue;
    run.joints[std::stoi(f[0])][f[3]] = {std::stod(f[4]), std::stod(f[5]), std::stod(f[6])};
  }
  std::ifstream summary(dir / (path + "_out/summary.json"));
  run.summary = nlohmann::json::parse(summary);
  return run;
}

TEST(WorldFrame, AWalkTowardsTheCameraComesNearerOnTheFloor) {
  test::TempDir dir;
  const WorldRun run = RunWorld(dir, "towards", "");
  EXPECT_EQ(run.header, "frame,time_s,track,joint,x_m,y_m,z_m,confidence,reprojection_error");
  ASSERT_GE(run.joints.size(), 35u);
  const auto& first = run.joints.begin()->second.at("waist");
  const auto& last = run.joints.rbegin()->second.at("waist");
  EXPECT_GT(first[2], -9.5);  // truth -8 m
  EXPECT_LT(first[2], -6.5);
  EXPECT_GT(last[2], -3.0);  // truth -2 m
  EXPECT_LT(last[2], -1.2);
  EXPECT_NEAR(last[2] - first[2], 6.0, 1.0);
  std::vector<double> waist_height, lower_ankle, across;
  for (const auto& [frame, joints] : run.joints) {
    waist_height.push_back(joints.at("waist")[1]);
    across.push_back(joints.at("waist")[0]);
    lower_ankle.push_back(std::min(joints.at("l_ankle")[1], joints.at("r_ankle")[1]));
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  EXPECT_NEAR(median(waist_height), 0.86, 0.3);  // the clip's waist, 0.85-0.89 m above its floor
  EXPECT_NEAR(median(across), 0.3, 0.4);         // 0.3 m right of the camera's axis
  EXPECT_NEAR(median(lower_ankle), 0.08, 0.1);   // a foot on the floor
  const nlohmann::json& c = run.summary["coordinates"];
  EXPECT_EQ(c["frame"], "world");
  EXPECT_EQ(c["units"], "m");
  EXPECT_NEAR(c["camera_height_m"].get<double>(), 1.5, 0.6);
}

TEST(WorldFrame, CameraAndViewFramesAndBadOptions) {
  test::TempDir dir;
  const WorldRun camera = RunWorld(dir, "across", "--frame camera");
  ASSERT_FALSE(camera.joints.empty());
  // In the camera frame the person is in front (z > 0), about 5 m away; the
  // waist 0.64 m below the camera, which looks 8 degrees down: y = 0.64 cos 8 - 5 sin 8 = -0.06 m (y down).
  const auto& waist = camera.joints.begin()->second.at("waist");
  EXPECT_NEAR(waist[2], 5.0, 1.2);
  EXPECT_NEAR(waist[1], -0.06, 0.3);
  EXPECT_EQ(camera.summary["coordinates"]["frame"], "camera");
  const auto bad = test::RunPlcr("video --keypoints " + (dir / "across/openpose") + " --no-video --frame room --out " +
                                 (dir / "bad"));
  EXPECT_EQ(bad.exit_code, 3) << bad.output;  // an invalid option
  EXPECT_NE(bad.output.find("--frame"), std::string::npos) << bad.output;
  const auto fov = test::RunPlcr("video --keypoints " + (dir / "across/openpose") + " --no-video --fov-deg 200 --out " +
                                 (dir / "bad"));
  EXPECT_EQ(fov.exit_code, 3) << fov.output;
  EXPECT_NE(fov.output.find("--fov-deg"), std::string::npos) << fov.output;
}

using test::BigEndian32;
using test::Mp4Box;

// The MP4 with a QuickTime 'meta' (mdta keys) appended to its 'moov', as a
// phone writes the camera's 35 mm-equivalent focal length. A fragmented MP4's
// samples are addressed from their 'moof' boxes, so a larger moov moves
// nothing the player reads.
std::string WithFocalLength(const std::string& mp4, const std::string& f35) {
  const std::string key = "com.apple.quicktime.camera.focal_length.35mm_equivalent";
  const std::string meta =
      Mp4Box("meta", Mp4Box("hdlr", BigEndian32(0) + BigEndian32(0) + "mdta" + std::string(13, '\0')) +
                         Mp4Box("keys", BigEndian32(0) + BigEndian32(1) +
                                            BigEndian32(static_cast<uint32_t>(8 + key.size())) + "mdta" + key) +
                         Mp4Box("ilst", Mp4Box(BigEndian32(1), Mp4Box("data", BigEndian32(1) + BigEndian32(0) + f35))));
  size_t at = 0;
  while (at + 8 <= mp4.size()) {
    const uint32_t size =
        (uint32_t{static_cast<uint8_t>(mp4[at])} << 24) | (uint32_t{static_cast<uint8_t>(mp4[at + 1])} << 16) |
        (uint32_t{static_cast<uint8_t>(mp4[at + 2])} << 8) | uint32_t{static_cast<uint8_t>(mp4[at + 3])};
    if (mp4.compare(at + 4, 4, "moov") == 0) {
      return mp4.substr(0, at) + BigEndian32(static_cast<uint32_t>(size + meta.size())) + mp4.substr(at + 4, size - 4) +
             meta + mp4.substr(at + size);
    }
    if (size < 8) break;
    at += size;
  }
  ADD_FAILURE() << "no moov box";
  return mp4;
}

// A phone's video says its focal length: plcr video uses it when neither
// --focal-px nor --fov-deg is given (by the picture's diagonal), and says so.
TEST(WorldFrame, FocalLengthFromTheVideosMetadata) {
  test::TempDir dir;
  const std::string sample = std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30";
  const auto overlay = test::RunPlcr("video --keypoints " + sample + "/openpose --video " + sample +
                                     "/video.mp4 --fragmented-mp4 --no-bvh --out " + (dir / "overlay") + " --quiet");
  ASSERT_EQ(overlay.exit_code, 0) << overlay.output;
  const std::string phone = dir / "phone.mp4";
  std::ofstream(phone, std::ios::binary) << WithFocalLength(test::ReadFile(dir / "overlay/overlay.mp4"), "26");
  auto run = [&](const std::string& name, const std::string& extra) {
    const auto r = test::RunPlcr("video --keypoints " + sample + "/openpose --video " + phone + " --no-video --out " +
                                 (dir / name) + " --quiet " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    std::ifstream summary(dir / (name + "/summary.json"));
    return nlohmann::json::parse(summary);
  };
  const nlohmann::json with = run("metadata", "");
  const int width = with["input"]["width"], height = with["input"]["height"];
  EXPECT_NEAR(with["coordinates"]["focal_px"].get<double>(), 26 * std::hypot(width, height) / 43.2666, 0.01);
  EXPECT_NE(with["coordinates"]["focal_from"].get<std::string>().find("metadata"), std::string::npos)
      << with["coordinates"];
  // Given, the field of view comes first.
  const nlohmann::json fov = run("fov", "--fov-deg 50");
  EXPECT_EQ(fov["coordinates"]["focal_from"], "--fov-deg 50");
  EXPECT_NEAR(fov["coordinates"]["focal_px"].get<double>(), width / 2.0 / std::tan(25 * 3.14159265358979 / 180), 0.01);
}

// A focal length in the metadata that no camera has (0, 1e6 mm, a text) is
// not taken, and said: a warning naming the key and the value, and where the
// focal length came from instead.
TEST(WorldFrame, AnInvalidFocalLengthInTheMetadataIsWarnedOf) {
  test::TempDir dir;
  ASSERT_EQ(test::RunPlcr("synth --bvh " + test::TestData("cmu_16_01_head.bvh") +
                          " --stride 1 --frames 8 --width 160 "
                          "--height 120 --out " +
                          (dir / "s"))
                .exit_code,
            0);
  const auto overlay = test::RunPlcr("video --keypoints " + (dir / "s/openpose") + " --video " + (dir / "s/video.mp4") +
                                     " --fragmented-mp4 --no-bvh --frame view --out " + (dir / "overlay") + " --quiet");
  ASSERT_EQ(overlay.exit_code, 0) << overlay.output;
  const std::string key = "com.apple.quicktime.camera.focal_length.35mm_equivalent";
  int n = 0;
  for (const std::string value : {"0", "1000000", "wide"}) {
    const std::string phone = dir / ("phone" + std::to_string(n) + ".mp4");
    std::ofstream(phone, std::ios::binary) << WithFocalLength(test::ReadFile(dir / "overlay/overlay.mp4"), value);
    const std::string out = dir / ("out" + std::to_string(n++));
    const auto r = test::RunPlcr("video --keypoints " + (dir / "s/openpose") + " --video " + phone +
                                 " --no-video --no-bvh --out " + out + " --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("plcr: warning: " + phone + ": the metadata's " + key + " = '" + value + "'"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("--fov-deg 65"), std::string::npos) << r.output;
    std::ifstream summary(out + "/summary.json");
    const nlohmann::json j = nlohmann::json::parse(summary);
    EXPECT_EQ(j["coordinates"]["focal_from"], "--fov-deg 65") << value;
  }
}

}  // namespace
}  // namespace plcr
