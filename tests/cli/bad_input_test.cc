// The bad inputs of README "Bad inputs", each through the plcr executable:
// the exit code, a message naming the file and the problem, and (for plcr
// video) a summary.json that never claims a complete run that was not.
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/mount.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace plcr {
namespace {

namespace fs = std::filesystem;

class BadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const auto synth = test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") +
                                     " --stride 1 --frames 40 " + "--width 320 --height 240 --out " + (*dir_ / "s"));
    ASSERT_EQ(synth.exit_code, 0) << synth.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Dir(const std::string& name) { return *dir_ / name; }
  // A copy of the sample's OpenPose folder with frame 3 replaced by `json`.
  static std::string FolderWithFrame3(const std::string& name, const std::string& json) {
    const std::string folder = Dir(name);
    fs::create_directories(folder);
    for (const auto& e : fs::directory_iterator(Dir("s/openpose")))
      fs::copy_file(e.path(), folder + "/" + e.path().filename().string());
    std::ofstream(folder + "/synth_000000000003_keypoints.json") << json;
    return folder;
  }
  static nlohmann::json Summary(const std::string& out) {
    std::ifstream in(out + "/summary.json");
    return nlohmann::json::parse(in);
  }
  static void Expect(const test::CommandResult& r, int code, std::initializer_list<std::string> parts) {
    EXPECT_EQ(r.exit_code, code) << r.output;
    for (const std::string& part : parts)
      EXPECT_NE(r.output.find(part), std::string::npos) << "missing '" << part << "' in: " << r.output;
  }
  // The long CSV rows of one standing figure (18 joints) at (dx, dy).
  static std::string Figure(long frame, int track, double dx = 0, double dy = 0) {
    static const char* const kJoints[18][3] = {
        {"waist", "100", "150"},  {"spine", "100", "130"},     {"chest", "100", "110"},    {"neck", "100", "90"},
        {"head", "100", "75"},    {"head_top", "100", "60"},   {"r_shoulder", "85", "95"}, {"r_elbow", "80", "120"},
        {"r_wrist", "78", "145"}, {"l_shoulder", "115", "95"}, {"l_elbow", "120", "120"},  {"l_wrist", "122", "145"},
        {"r_hip", "92", "150"},   {"r_knee", "92", "185"},     {"r_ankle", "92", "220"},   {"l_hip", "108", "150"},
        {"l_knee", "108", "185"}, {"l_ankle", "108", "220"}};
    std::ostringstream rows;
    for (const auto& j : kJoints)
      rows << frame << "," << track << "," << j[0] << "," << std::stod(j[1]) + dx << "," << std::stod(j[2]) + dy
           << ",0.9\n";
    return rows.str();
  }
  static std::string Csv(const std::string& name, const std::string& rows) {
    std::ofstream(Dir(name)) << "frame,track,joint,x,y,confidence\n" << rows;
    return Dir(name);
  }
  // A folder with a copy of the sample's frame 0 named `file`.
  static std::string FolderWithOneFile(const std::string& name, const std::string& file) {
    fs::create_directories(Dir(name));
    fs::copy_file(Dir("s/openpose/synth_000000000000_keypoints.json"), Dir(name) + "/" + file);
    return Dir(name);
  }
  static test::TempDir* dir_;
};
test::TempDir* BadInput::dir_ = nullptr;

TEST_F(BadInput, MissingFileEmptyFolderAndDirectoryAsFile) {
  Expect(test::RunPlcr("video --keypoints " + Dir("nope") + " --out " + Dir("o1")), 2, {Dir("nope")});
  fs::create_directories(Dir("empty"));
  Expect(test::RunPlcr("video --keypoints " + Dir("empty") + " --out " + Dir("o2")), 2,
         {Dir("empty"), "keypoints.json"});
  Expect(test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --video " + Dir("s") + " --out " + Dir("o3")), 2,
         {Dir("s")});
  EXPECT_FALSE(fs::exists(Dir("o1/summary.json")));
}

TEST_F(BadInput, BrokenKeypointFiles) {
  Expect(test::RunPlcr("video --keypoints " +
                       FolderWithFrame3("trunc", "{\"version\":1.3,\"people\":[{\"pose_keypoints_2d\":[1,2") +
                       " --out " + Dir("o4")),
         2, {"synth_000000000003_keypoints.json", "byte"});
  Expect(test::RunPlcr("video --keypoints " +
                       FolderWithFrame3("type", "{\"people\":[{\"pose_keypoints_2d\":[\"a\",2,3]}]}") + " --out " +
                       Dir("o5")),
         2, {"synth_000000000003_keypoints.json"});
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
  Expect(test::RunPlcr("lift --input " + Dir("columns.csv") + " --output " + Dir("l.csv")), 2,
         {"columns.csv:1", "confidence"});
}

TEST_F(BadInput, AllConfidencesZeroFailFramesButTheRunGoesOn) {
  std::string zero = "{\"people\":[{\"pose_keypoints_2d\":[10,10,0";
  for (int i = 1; i < 25; ++i) zero += ",10,10,0";
  zero += "]}]}";
  const std::string folder = Dir("zero");
  fs::create_directories(folder);
  for (int i = 0; i < 5; ++i) std::ofstream(folder + "/z_00000000000" + std::to_string(i) + "_keypoints.json") << zero;
  // By default each is a one-detection track, dropped as too short (and counted).
  const auto dropped = test::RunPlcr("video --keypoints " + folder + " --out " + Dir("o9d") + " --quiet");
  ASSERT_EQ(dropped.exit_code, 0) << dropped.output;
  EXPECT_EQ(Summary(Dir("o9d"))["tracking"]["dropped_detections"], 5);
  EXPECT_EQ(Summary(Dir("o9d"))["tracks"].size(), 0u);
  const auto r = test::RunPlcr("video --keypoints " + folder + " --out " + Dir("o9") + " --quiet --min-track-frames 1");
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
  const auto r = test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --video " + Dir("s20/video.mp4") +
                               " --out " + Dir("o10") + " --quiet");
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
    if (fs::exists(Dir("o12/summary.json"))) {
      EXPECT_EQ(Summary(Dir("o12"))["status"], "failed");
    }
  }
}

TEST_F(BadInput, BrokenModelsAndBvh) {
  const std::string model = std::string(PLCR_SOURCE_DIR) + "/models/default.plcr";
  std::ifstream in(model, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(Dir("truncated.plcr"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  Expect(test::RunPlcr("video --keypoints " + Dir("s/openpose") + " --model " + Dir("truncated.plcr") + " --out " +
                       Dir("o13")),
         2, {"truncated.plcr"});
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 1;
  std::ofstream(Dir("flipped.plcr"), std::ios::binary) << flipped;
  Expect(test::RunPlcr("model info " + Dir("flipped.plcr")), 2, {"flipped.plcr", "checksum"});
  std::string version = bytes;
  version[8] = 7;
  std::ofstream(Dir("version.plcr"), std::ios::binary) << version;
  Expect(test::RunPlcr("lift --model " + Dir("version.plcr") + " --input x --output y"), 2,
         {"version 7 is not supported"});
  // A BVH without the legs, and one with a wrong channel count.
  fs::create_directories(Dir("bvh"));
  std::ofstream(Dir("bvh/manifest.csv")) << "category,role,subject,trial\nwalking,main,01,legless\n";
  std::ofstream(Dir("bvh/legless.bvh"))
      << "HIERARCHY\nROOT hip\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition "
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

// A live run (a stream on stdin) whose disk fills up: the CSV it had
// flushed frame by frame is kept, complete up to the last whole frame (it
// used to be removed), exit 4 naming it, summary.json "failed" with the
// error (its room was reserved at the start).
TEST_F(BadInput, AFullDiskDuringAStreamKeepsTheRowsWritten) {
  std::string lines;
  for (int i = 0; i < 400; ++i) {
    std::ifstream in(Dir("s/openpose") + "/synth_" + std::string(12 - std::to_string(i % 40).size(), '0') +
                     std::to_string(i % 40) + "_keypoints.json");
    nlohmann::json frame = nlohmann::json::parse(in);
    frame["frame"] = i;
    lines += frame.dump() + "\n";
  }
  std::ofstream(Dir("stream.jsonl")) << lines;
  fs::create_directories(Dir("tiny_stream"));
  if (::mount("tmpfs", Dir("tiny_stream").c_str(), "tmpfs", 0, "size=128k") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root and mount rights)";
  struct Unmount {  // also when an assertion ends the test early
    std::string path;
    ~Unmount() { ::umount(path.c_str()); }
  } unmount{Dir("tiny_stream")};
  const std::string out = Dir("tiny_stream/out");
  const auto r = test::RunPlcr(
      "video --keypoints - --canvas 320x240 --no-video --no-bvh --frame view --max-tracks 10 --method plcr "
      "--out " +
      out + " --quiet < " + Dir("stream.jsonl"));
  const std::string csv = test::ReadFile(out + "/trajectories.csv");
  std::vector<std::string> left;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(out, ec)) left.push_back(e.path().filename().string());
  nlohmann::json summary;
  if (fs::exists(out + "/summary.json")) summary = Summary(out);
  // With the BVH too (whichever fills the disk first): every error said once, the CSV's frames whole.
  const std::string out_bvh = Dir("tiny_stream/bvh");
  fs::remove_all(out);
  const auto with_bvh = test::RunPlcr(
      "video --keypoints - --canvas 320x240 --no-video --frame view --max-tracks 10 --method plcr "
      "--out " +
      out_bvh + " --quiet < " + Dir("stream.jsonl"));
  const std::string csv_bvh = test::ReadFile(out_bvh + "/trajectories.csv");
  EXPECT_EQ(with_bvh.exit_code, 4) << with_bvh.output;
  for (const std::string file : {"/trajectories.csv: write failed", "/track_0.bvh: write failed"}) {
    const size_t first = with_bvh.output.find(file);
    if (first != std::string::npos) {
      EXPECT_EQ(with_bvh.output.find(file, first + 1), std::string::npos) << with_bvh.output;
    }
  }
  ASSERT_FALSE(csv_bvh.empty());
  EXPECT_EQ((std::count(csv_bvh.begin(), csv_bvh.end(), '\n') - 1) % 18, 0);
  Expect(r, 4, {out + "/trajectories.csv", "No space left on device"});
  ASSERT_FALSE(csv.empty()) << "trajectories.csv was not kept; left: " << testing::PrintToString(left);
  EXPECT_EQ(csv.back(), '\n');
  const long rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_GT(rows, 18);
  EXPECT_LT(rows, 400 * 18);
  EXPECT_EQ(rows % 18, 0) << "a frame cut in the middle";
  std::istringstream text(csv);
  std::string line;
  while (std::getline(text, line)) EXPECT_EQ(std::count(line.begin(), line.end(), ','), 8) << line;
  for (const std::string& name : left) EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
  ASSERT_TRUE(summary.is_object()) << "no summary.json; left: " << testing::PrintToString(left);
  EXPECT_EQ(summary["status"], "failed");
  EXPECT_NE(summary["error"].get<std::string>().find("trajectories.csv: write failed: No space left on device"),
            std::string::npos)
      << summary["error"];
  EXPECT_EQ(summary["timing"]["frames"].get<long>(), rows / 18);
  EXPECT_NE(summary["outputs"].dump().find("trajectories.csv"), std::string::npos) << summary["outputs"];
}

// Frame numbers are 0 to 10,000,000 in every reader: near INT_MAX the frame
// counter of plcr video wrapped and the run never ended; a negative CSV frame
// was dropped with a video and gave a negative time_s without one.
TEST_F(BadInput, FrameNumbersOutsideTheRange) {
  const auto start = std::chrono::steady_clock::now();
  Expect(test::RunPlcr("video -k " + FolderWithOneFile("int_max", "a_002147483647_keypoints.json") + " --out " +
                       Dir("f1")),
         2, {"a_002147483647_keypoints.json", "frame number 2147483647", "out of range (0 to 10000000)"});
  EXPECT_FALSE(fs::exists(Dir("f1/overlay.mp4.part")));
  Expect(
      test::RunPlcr("video -k " + FolderWithOneFile("above", "a_000010000001_keypoints.json") + " --out " + Dir("f2")),
      2, {"a_000010000001_keypoints.json", "10000001", "out of range"});
  const std::string big = Csv("frame_int_max.csv", Figure(0, 0) + Figure(2147483647, 0));
  Expect(test::RunPlcr("video -k " + big + " --out " + Dir("f3")), 2,
         {"frame_int_max.csv:20", "column 'frame'", "2147483647 is out of range (frame numbers are 0 to 10000000)"});
  Expect(test::RunPlcr("lift --input " + big + " --output " + Dir("f3.csv")), 2, {"frame_int_max.csv:20", "'frame'"});
  Expect(test::RunPlcr("video -k " + Csv("frame_2e10.csv", Figure(20000000000, 0)) + " --out " + Dir("f4")), 2,
         {"frame_2e10.csv:2", "column 'frame'", "out of range"});
  std::ifstream in(test::TestData("keypoints/coco17_numeric_ids.json"));
  nlohmann::json coco = nlohmann::json::parse(in);
  coco[1]["image_id"] = 2147483647;
  std::ofstream(Dir("int_max.json")) << coco.dump();
  Expect(test::RunPlcr("video -k " + Dir("int_max.json") + " --out " + Dir("f5")), 2,
         {"int_max.json", "[1].image_id", "2147483647 is out of range (0 to 10000000)"});
  coco[1]["image_id"] = "frame_002147483647.png";
  std::ofstream(Dir("int_max_name.json")) << coco.dump();
  Expect(test::RunPlcr("video -k " + Dir("int_max_name.json") + " --out " + Dir("f6")), 2,
         {"int_max_name.json", "[1].image_id", "out of range"});
  // Negative CSV frames: refused with and without a video, in plcr lift too.
  const std::string negative = Csv("negative.csv", Figure(0, 0) + Figure(-1, 0));
  for (const std::string& video : {std::string(), " --video " + Dir("s/video.mp4")})
    Expect(test::RunPlcr("video -k " + negative + video + " --out " + Dir("f7")), 2,
           {"negative.csv:20", "column 'frame': -1 is negative"});
  Expect(test::RunPlcr("lift --input " + negative + " --output " + Dir("f7.csv")), 2, {"negative.csv:20", "negative"});
  EXPECT_FALSE(fs::exists(Dir("f7/trajectories.csv")));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60.0);
  // The last frame number allowed works.
  const auto last = test::RunPlcr("video -k " + FolderWithOneFile("last", "a_000010000000_keypoints.json") + " --out " +
                                  Dir("f8") + " --quiet");
  ASSERT_EQ(last.exit_code, 0) << last.output;
  EXPECT_EQ(Summary(Dir("f8"))["tracks"]["0"]["first_frame"], 10000000);
}

// Without --video the keypoint frames span at most 1,000,000 frames; within
// that, a track's gap costs no memory and, with --no-video, no work.
TEST_F(BadInput, FrameSpanBeyondTheLimit) {
  const auto start = std::chrono::steady_clock::now();
  const std::string far = Csv("far.csv", Figure(0, 0) + Figure(3000000, 0));
  for (const std::string& no_video : {std::string(" --no-video"), std::string()})
    Expect(test::RunPlcr("video -k " + far + no_video + " --out " + Dir("g1")), 2,
           {"far.csv", "frames 0 to 3000000 span 3000001 frames", "more than the 1000000"});
  EXPECT_FALSE(fs::exists(Dir("g1/track_0.bvh")));
  EXPECT_FALSE(fs::exists(Dir("g1/summary.json")));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0);
  // With the video the frames are the video's: the far one is beyond its end.
  const auto with_video = test::RunPlcr("video -k " + far + " --video " + Dir("s/video.mp4") + " --no-video --out " +
                                        Dir("g2") + " --quiet");
  ASSERT_EQ(with_video.exit_code, 0) << with_video.output;
  EXPECT_EQ(Summary(Dir("g2"))["input"]["keypoint_frames_beyond_video"], 1);
  // A gap within the limit: the counts and the BVH are as if every frame had been visited.
  const auto gap =
      test::RunPlcr("video -k " + Csv("gap.csv", Figure(5, 0) + Figure(20004, 0, 30) + Figure(20004, 1, 300)) +
                    " --no-video --out " + Dir("g3") + " --quiet");
  ASSERT_EQ(gap.exit_code, 0) << gap.output;
  const auto j = Summary(Dir("g3"));
  EXPECT_EQ(j["timing"]["frames"], 20000);
  EXPECT_EQ(j["input"]["frames_without_keypoints"], 19998);
  EXPECT_EQ(j["tracks"]["0"]["last_frame"], 20004);
  std::ifstream bvh(Dir("g3/track_0.bvh"));
  std::string text((std::istreambuf_iterator<char>(bvh)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("Frames: 20000\n"), std::string::npos);
  // The gap repeats the first frame's line.
  const size_t motion = text.find("Frame Time:");
  ASSERT_NE(motion, std::string::npos);
  const size_t first = text.find('\n', motion) + 1, second = text.find('\n', first) + 1;
  const std::string first_line = text.substr(first, second - first);
  EXPECT_EQ(text.substr(second, first_line.size()), first_line);
  EXPECT_EQ(std::count(text.begin() + static_cast<long>(first), text.end(), '\n'), 20000);
  EXPECT_NE(std::string(text.end() - static_cast<long>(first_line.size()), text.end()), first_line);
}

// The canvas without --video comes from a robust extent of the keypoints, at
// most 3840x2160; CSV coordinates beyond 1e7 are refused like JSON ones.
TEST_F(BadInput, OutlierKeypointsAndHugeCoordinates) {
  const auto clean = test::RunPlcr("video -k " + Dir("s/openpose") + " --no-video --out " + Dir("h1") + " --quiet");
  ASSERT_EQ(clean.exit_code, 0) << clean.output;
  const auto clean_summary = Summary(Dir("h1"));
  EXPECT_FALSE(clean_summary["input"]["keypoints_outside_frame"].get<bool>());
  // One wrist at (9e6, 9e6) in 1 of 40 frames.
  std::ifstream in(Dir("s/openpose/synth_000000000003_keypoints.json"));
  nlohmann::json frame = nlohmann::json::parse(in);
  auto& pose = frame["people"][0]["pose_keypoints_2d"];
  pose[3 * 4] = 9e6, pose[3 * 4 + 1] = 9e6, pose[3 * 4 + 2] = 0.9;  // BODY_25 4 = RWrist
  const std::string folder = FolderWithFrame3("outlier", frame.dump());
  const auto outlier = test::RunPlcr("video -k " + folder + " --no-video --out " + Dir("h2") + " --quiet");
  ASSERT_EQ(outlier.exit_code, 0) << outlier.output;
  const auto j = Summary(Dir("h2"));
  EXPECT_EQ(j["input"]["width"], clean_summary["input"]["width"]);
  EXPECT_EQ(j["input"]["height"], clean_summary["input"]["height"]);
  EXPECT_TRUE(j["input"]["keypoints_outside_frame"].get<bool>());
  // And with the overlay: drawn clipped on the small canvas.
  const auto drawn = test::RunPlcr("video -k " + folder + " --out " + Dir("h3") + " --quiet");
  ASSERT_EQ(drawn.exit_code, 0) << drawn.output;
  EXPECT_EQ(Summary(Dir("h3"))["input"]["width"], clean_summary["input"]["width"]);
  EXPECT_LT(fs::file_size(Dir("h3/overlay.mp4")), 5u << 20);
  // Keypoints of a big frame: the canvas stops at 3840x2160.
  std::string rows;
  for (int f = 0; f < 3; ++f) rows += Figure(f, 0, 5000, 3000);
  const auto large =
      test::RunPlcr("video -k " + Csv("large.csv", rows) + " --no-video --out " + Dir("h4") + " --quiet");
  ASSERT_EQ(large.exit_code, 0) << large.output;
  EXPECT_EQ(Summary(Dir("h4"))["input"]["width"], 3840);
  EXPECT_EQ(Summary(Dir("h4"))["input"]["height"], 2160);
  EXPECT_TRUE(Summary(Dir("h4"))["input"]["keypoints_outside_frame"].get<bool>());
  // x = 3e9 overflowed the canvas width and the run blamed overlay.mp4 (exit 4).
  std::string huge = Figure(0, 0);
  huge.replace(huge.find("100,150"), 3, "3e9");
  const std::string huge_csv = Csv("huge.csv", huge);
  Expect(test::RunPlcr("video -k " + huge_csv + " --out " + Dir("h5")), 2,
         {"huge.csv:2", "column 'x'", "3e9 is out of range (|value| > 1e7)"});
  EXPECT_FALSE(fs::exists(Dir("h5/overlay.mp4.part")));
  Expect(test::RunPlcr("lift --input " + huge_csv + " --output " + Dir("h5.csv")), 2, {"huge.csv:2", "column 'x'"});
  Expect(test::RunPlcr("video -k " + Csv("huge_confidence.csv", "0,0,head,1,1,2e7\n") + " --out " + Dir("h6")), 2,
         {"huge_confidence.csv:2", "column 'confidence'", "out of range"});
}

// Every keypoint reader reads a file of at most 256 MiB, and no devices.
TEST_F(BadInput, OversizedAndNonRegularKeypointFiles) {
  const auto start = std::chrono::steady_clock::now();
  for (const std::string format : {"csv", "coco", "openpose"})
    Expect(test::RunPlcr("video -k /dev/zero --format " + format + " --out " + Dir("z1")), 2, {"/dev/zero"});
  Expect(test::RunPlcr("video -k /dev/zero --format csv --out " + Dir("z1")), 2, {"/dev/zero", "not a regular file"});
  Expect(test::RunPlcr("lift --input /dev/zero --output " + Dir("z1.csv")), 2, {"/dev/zero", "not a regular file"});
  // Sparse files one byte over the limit: refused before a byte is read.
  const uintmax_t over = (uintmax_t{256} << 20) + 1;
  for (const std::string name : {"big.csv", "big.json"}) {
    std::ofstream(Dir(name)) << (name == "big.csv" ? "frame,track,joint,x,y,confidence\n" : "[");
    fs::resize_file(Dir(name), over);
    Expect(test::RunPlcr("video -k " + Dir(name) + " --out " + Dir("z2")), 2,
           {Dir(name), "is 268435457 bytes, more than the 256 MiB an input file may have"});
  }
  Expect(test::RunPlcr("lift --input " + Dir("big.csv") + " --output " + Dir("z2.csv")), 2, {"big.csv", "256 MiB"});
  const std::string folder = FolderWithOneFile("big_frame", "a_000000000000_keypoints.json");
  std::ofstream(folder + "/a_000000000001_keypoints.json") << "{\"people\":[]}";
  fs::resize_file(folder + "/a_000000000001_keypoints.json", over);
  Expect(test::RunPlcr("video -k " + folder + " --out " + Dir("z3")), 2, {"a_000000000001_keypoints.json", "256 MiB"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 60.0);
  // A pipe is read, up to the limit.
  const std::string fifo = Dir("keypoints.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string small = Csv("small.csv", Figure(0, 0));
  auto through_fifo = [&](const std::string& writer) {
    return test::RunPlcr("lift --quiet --input " + fifo + " --output " + Dir("z4.csv") + " 2>&1 & " + writer + " > " +
                         fifo + " 2>/dev/null; wait $!");
  };
  const auto piped = through_fifo("cat " + small);
  EXPECT_EQ(piped.exit_code, 0) << piped.output;
  EXPECT_TRUE(fs::exists(Dir("z4.csv")));
  Expect(through_fifo("head -c 300000000 /dev/zero"), 2, {fifo, "has more than the 256 MiB an input file may have"});
}

}  // namespace
}  // namespace plcr
