// The bad inputs of README "Bad inputs", each through the plcr executable:
// the exit code, a message naming the file and the problem, and (for plcr
// video) a summary.json that never claims a complete run that was not.
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/mount.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace plcr {
namespace {

namespace fs = std::filesystem;

class BadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const auto synth = test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") + " --stride 1 --frames 40 " +
                                     "--width 320 --height 240 --out " + (*dir_ / "s"));
    ASSERT_EQ(synth.exit_code, 0) << synth.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Dir(const std::string& name) { return *dir_ / name; }
  // A copy of the sample's OpenPose folder with frame 3 replaced by `json`.
  static std::string FolderWithFrame3(const std::string& name, const std::string& json) {
    const std::string folder = Dir(name);
    fs::create_directories(folder);
    for (const auto& e : fs::directory_iterator(Dir("s/openpose"))) fs::copy_file(e.path(), folder + "/" + e.path().filename().string());
    std::ofstream(folder + "/synth_000000000003_keypoints.json") << json;
    return folder;
  }
  static nlohmann::json Summary(const std::string& out) {
    std::ifstream in(out + "/summary.json");
    return nlohmann::json::parse(in);
  }
  static void Expect(const test::CommandResult& r, int code, std::initializer_list<std::string> parts) {
    EXPECT_EQ(r.exit_code, code) << r.output;
    for (const std::string& part : parts) EXPECT_NE(r.output.find(part), std::string::npos) << "missing '" << part << "' in: " << r.output;
  }
  static test::TempDir* dir_;
};
test::TempDir* BadInput::dir_ = nullptr;

TEST_F(BadInput, MissingFileEmptyFolderAndDirectoryAsFile) {
  Expect(test::RunPlcr("video --keypoints " + Dir("nope") + " --out " + Dir("o1")), 2, {Dir("nope")});
  fs::create_directories(Dir("empty"));
  Expect(test::RunPlcr("video --keypoints " + Dir("empty") + " --out " + Dir("o2")), 2, {Dir("empty"), "keypoints.json"});
  Expect(test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --video " + Dir("s") + " --out " + Dir("o3")), 2, {Dir("s")});
  EXPECT_FALSE(fs::exists(Dir("o1/summary.json")));
}

TEST_F(BadInput, BrokenKeypointFiles) {
  Expect(test::RunPlcr("video --keypoints " + FolderWithFrame3("trunc", "{\"version\":1.3,\"people\":[{\"pose_keypoints_2d\":[1,2") +
                       " --out " + Dir("o4")), 2, {"synth_000000000003_keypoints.json", "byte"});
  Expect(test::RunPlcr("video --keypoints " + FolderWithFrame3("type", "{\"people\":[{\"pose_keypoints_2d\":[\"a\",2,3]}]}") +
                       " --out " + Dir("o5")), 2, {"synth_000000000003_keypoints.json"});
  std::string sixty = "{\"people\":[{\"pose_keypoints_2d\":[1";
  for (int i = 1; i < 60; ++i) sixty += ",1";
  Expect(test::RunPlcr("video --keypoints " + FolderWithFrame3("length", sixty + "]}]}") + " --out " + Dir("o6")), 2,
         {"synth_000000000003_keypoints.json", "60"});
  std::string huge = "{\"people\":[{\"pose_keypoints_2d\":[1e9";
  for (int i = 1; i < 75; ++i) huge += ",1";
  Expect(test::RunPlcr("video --keypoints " + FolderWithFrame3("huge", huge + "]}]}") + " --out " + Dir("o7")), 2,
         {"synth_000000000003_keypoints.json", "out of range"});
  std::ofstream(Dir("nan.csv")) << "frame,track,joint,x,y,confidence\n0,0,head,nan,1,1\n";
  Expect(test::RunPlcr("video --keypoints " + Dir("nan.csv") + " --out " + Dir("o8")), 2, {"nan.csv:2", "not finite"});
  std::ofstream(Dir("columns.csv")) << "frame,track,joint,x,y\n0,0,head,1,1\n";
  Expect(test::RunPlcr("lift --input " + Dir("columns.csv") + " --output " + Dir("l.csv")), 2, {"columns.csv:1", "confidence"});
}

TEST_F(BadInput, AllConfidencesZeroFailFramesButTheRunGoesOn) {
  std::string zero = "{\"people\":[{\"pose_keypoints_2d\":[10,10,0";
  for (int i = 1; i < 25; ++i) zero += ",10,10,0";
  zero += "]}]}";
  const std::string folder = Dir("zero");
  fs::create_directories(folder);
  for (int i = 0; i < 5; ++i) std::ofstream(folder + "/z_00000000000" + std::to_string(i) + "_keypoints.json") << zero;
  const auto r = test::RunPlcr("video --keypoints " + folder + " --out " + Dir("o9") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = Summary(Dir("o9"));
  EXPECT_EQ(j["status"], "complete");
  // Detections without a usable joint cannot be matched to a track: each is its own track, failed.
  int failed = 0;
  for (const auto& [id, track] : j["tracks"].items()) failed += track["failed_frames"].get<int>();
  EXPECT_EQ(failed, 5);
  std::ifstream csv(Dir("o9/trajectories.csv"));
  std::string line;
  std::getline(csv, line);
  int nan_rows = 0;
  while (std::getline(csv, line)) nan_rows += line.find("nan") != std::string::npos;
  EXPECT_EQ(nan_rows, 5 * 18);
}

TEST_F(BadInput, KeypointsBeyondTheVideoAndATruncatedVideo) {
  // 40 keypoint frames, a 20-frame video: the rest is counted, not invented.
  const auto shorter = test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") +
                                     " --stride 1 --frames 20 --width 320 --height 240 --out " + Dir("s20"));
  ASSERT_EQ(shorter.exit_code, 0);
  const auto r = test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --video " + Dir("s20/video.mp4") + " --out " +
                               Dir("o10") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto j = Summary(Dir("o10"));
  EXPECT_EQ(j["input"]["video_frames"], 20);
  EXPECT_EQ(j["input"]["keypoint_frames_beyond_video"], 20);
  // Cut the video in half: it ends early, and the summary says so.
  const auto size = fs::file_size(Dir("s/video.mp4"));
  fs::copy_file(Dir("s/video.mp4"), Dir("cut.mp4"));
  fs::resize_file(Dir("cut.mp4"), size / 2);
  const auto cut = test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --video " + Dir("cut.mp4") + " --out " +
                                 Dir("o11") + " --quiet");
  if (cut.exit_code == 0) {
    j = Summary(Dir("o11"));
    EXPECT_TRUE(j["input"]["video_truncated"].get<bool>());
    EXPECT_LT(j["input"]["video_frames"].get<int>(), 40);
  } else {
    Expect(cut, 2, {"cut.mp4"});  // the header itself may be cut off
  }
}

TEST_F(BadInput, CorruptVideoFailsWithASummarySayingSo) {
  fs::copy_file(Dir("s/video.mp4"), Dir("corrupt.mp4"));
  {
    std::fstream f(Dir("corrupt.mp4"), std::ios::in | std::ios::out | std::ios::binary);
    const auto size = static_cast<long>(fs::file_size(Dir("corrupt.mp4")));
    std::mt19937 rng(3);
    for (long at = size / 3; at < 2 * size / 3; at += 97) {
      f.seekp(at);
      f.put(static_cast<char>(rng()));
    }
  }
  const auto r = test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --video " + Dir("corrupt.mp4") + " --out " +
                               Dir("o12") + " --quiet");
  if (r.exit_code == 0) {
    // The decoder concealed the damage: the run is complete, and says how many frames it saw.
    EXPECT_EQ(Summary(Dir("o12"))["status"], "complete");
  } else {
    Expect(r, 2, {"corrupt.mp4"});
    if (fs::exists(Dir("o12/summary.json"))) EXPECT_EQ(Summary(Dir("o12"))["status"], "failed");
  }
}

TEST_F(BadInput, BrokenModelsAndBvh) {
  const std::string model = std::string(PLCR_SOURCE_DIR) + "/models/default.plcr";
  std::ifstream in(model, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(Dir("truncated.plcr"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  Expect(test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --model " + Dir("truncated.plcr") + " --out " + Dir("o13")), 2,
         {"truncated.plcr"});
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 1;
  std::ofstream(Dir("flipped.plcr"), std::ios::binary) << flipped;
  Expect(test::RunPlcr("model info " + Dir("flipped.plcr")), 2, {"flipped.plcr", "checksum"});
  std::string version = bytes;
  version[8] = 7;
  std::ofstream(Dir("version.plcr"), std::ios::binary) << version;
  Expect(test::RunPlcr("lift --model " + Dir("version.plcr") + " --input x --output y"), 2, {"version 7 is not supported"});
  // A BVH without the legs, and one with a wrong channel count.
  fs::create_directories(Dir("bvh"));
  std::ofstream(Dir("bvh/manifest.csv")) << "category,role,subject,trial\nwalking,main,01,legless\n";
  std::ofstream(Dir("bvh/legless.bvh")) << "HIERARCHY\nROOT hip\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition "
                                           "Zrotation Xrotation Yrotation\nJOINT abdomen\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation "
                                           "Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 5 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: "
                                           "0.0083\n0 0 0 0 0 0 0 0 0\n";
  Expect(test::RunPlcr("train --data " + Dir("bvh") + " --out " + Dir("m.plcr")), 2, {"legless.bvh", "lacks"});
  std::ofstream(Dir("bvh/legless.bvh")) << "HIERARCHY\nROOT hip\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition\n}\n";
  Expect(test::RunPlcr("train --data " + Dir("bvh") + " --out " + Dir("m.plcr")), 2, {"legless.bvh:5"});
}

TEST_F(BadInput, UnwritableOutputAndFullDisk) {
  std::ofstream(Dir("a_file")) << "x";
  Expect(test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --out " + Dir("a_file/out")), 4, {"a_file/out"});
  // A 256 KiB tmpfs: the outputs do not fit.
  fs::create_directories(Dir("tiny"));
  if (::mount("tmpfs", Dir("tiny").c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root and mount rights)";
  const auto r = test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --video " + Dir("s/video.mp4") + " --out " +
                               Dir("tiny/out") + " --crf 0 --quiet");
  ::umount(Dir("tiny").c_str());
  EXPECT_EQ(r.exit_code, 4) << r.output;
}

}  // namespace
}  // namespace plcr
