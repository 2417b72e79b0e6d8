// plcr video end to end on a sample made by plcr synth (from the CMU excerpt
// in tests/data, so the core suite needs nothing outside the repository).
#include "io/bvh.h"
#include "reconstruct/one_euro.h"
#include "pipeline/video_pipeline.h"
#include "util/file.h"
#include "video/video_io.h"
#include "../common/test_util.h"

#include <numbers>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <csignal>
#include <cstdio>
#include <sys/wait.h>
#include <unistd.h>

namespace plcr {
namespace {

namespace fs = std::filesystem;

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) { return test::ReadCsvRows(path); }

class VideoPipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const auto synth =
        test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") + " --stride 1 --frames 40 " +
                      "--width 320 --height 240 --out " + (*dir_ / "sample"));
    ASSERT_EQ(synth.exit_code, 0) << synth.output;
    const auto video = test::RunPlcr("video --keypoints " + (*dir_ / "sample/openpose") + " --video " +
                                     (*dir_ / "sample/video.mp4") + " --out " + (*dir_ / "out") + " --quiet");
    ASSERT_EQ(video.exit_code, 0) << video.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::TempDir* dir_;
};
test::TempDir* VideoPipelineTest::dir_ = nullptr;

TEST_F(VideoPipelineTest, OverlayDecodesWithTheRightFramesSizeAndRate) {
  auto reader = VideoReader::Open(*dir_ / "out/overlay.mp4");
  const auto input = VideoReader::Open(*dir_ / "sample/video.mp4");
  EXPECT_NEAR(reader->info().fps, input->info().fps, 1e-3);
  EXPECT_EQ(reader->info().height, 240);
  EXPECT_EQ(reader->info().width, 320);  // the 3D panel is an inset by default
  Image frame;
  int frames = 0;
  while (reader->Read(&frame)) ++frames;
  EXPECT_EQ(frames, 40);
  EXPECT_FALSE(fs::exists(PartPath(*dir_ / "out/overlay.mp4")));
}

TEST_F(VideoPipelineTest, CsvHasARowPerFrameTrackAndJoint) {
  const auto rows = ReadCsv(*dir_ / "out/trajectories.csv");
  ASSERT_FALSE(rows.empty());
  // The default --frame world: metres.
  EXPECT_EQ(rows[0], (std::vector<std::string>{"frame", "time_s", "track", "joint", "x_m", "y_m", "z_m", "confidence",
                                               "reprojection_error"}));
  EXPECT_EQ(rows.size(), 1u + 40u * kNumJoints);
  int finite = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][2], "0");
    EXPECT_EQ(rows[i][3], std::string(JointName(static_cast<int>((i - 1) % kNumJoints))));
    finite += std::isfinite(std::stod(rows[i][4])) ? 1 : 0;
  }
  EXPECT_EQ(finite, 40 * kNumJoints);
}

TEST_F(VideoPipelineTest, BvhReadsBackWithTheRootPositionsAndBoneDirections) {
  const auto rows = ReadCsv(*dir_ / "out/trajectories.csv");
  const BvhMotion bvh = ReadBvh(*dir_ / "out/track_0.bvh");
  ASSERT_EQ(bvh.frames.size(), 40u);
  std::array<int, kNumJoints> index{};
  for (int l = 0; l < kNumJoints; ++l) {
    index[l] = bvh.FindJoint(std::string(JointName(l)));
    ASSERT_GE(index[l], 0) << JointName(l);
  }
  double worst_root = 0, worst_angle = 0;
  for (int f = 0; f < 40; ++f) {
    const std::vector<Eigen::Vector3d> world = bvh.ForwardKinematics(f);
    JointPositions csv;
    for (int l = 0; l < kNumJoints; ++l) {
      const auto& r = rows[1 + f * kNumJoints + l];
      csv.col(l) << std::stod(r[4]), std::stod(r[5]), std::stod(r[6]);
    }
    csv *= 100;  // the CSV's metres, the BVH's centimetres
    worst_root = std::max(worst_root, (world[index[kWaist]] - csv.col(kWaist)).norm());
    for (const Bone& b : Bones()) {
      const Eigen::Vector3d a = (world[index[b.child]] - world[index[b.parent]]).normalized();
      const Eigen::Vector3d e = (csv.col(b.child) - csv.col(b.parent)).normalized();
      worst_angle = std::max(worst_angle, std::acos(std::clamp(a.dot(e), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
  }
  EXPECT_LT(worst_root, 0.02);  // the CSV's 4 decimals of a metre
  EXPECT_LT(worst_angle, 1.0);
}

TEST_F(VideoPipelineTest, SummaryDescribesTheRun) {
  std::ifstream in(*dir_ / "out/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["status"], "complete");
  EXPECT_EQ(j["tracks"]["0"]["frames"], 40);
  EXPECT_EQ(j["tracks"]["0"]["failed_frames"], 0);
  EXPECT_LT(j["tracks"]["0"]["mean_reprojection_error_px"].get<double>(), 10.0);
  EXPECT_EQ(j["options"]["format"], "openpose");
  EXPECT_FALSE(j["model"]["id"].get<std::string>().empty());
}

TEST(VideoPipeline, WithoutVideoAndWithoutOverlay) {
  test::TempDir dir;
  ASSERT_EQ(test::RunPlcr("synth --bvh " + test::TestData("cmu_16_01_head.bvh") +
                          " --stride 1 --frames 12 --width 320 "
                          "--height 240 --out " +
                          (dir / "s"))
                .exit_code,
            0);
  const auto blank = test::RunPlcr("video --keypoints " + (dir / "s/openpose") + " --out " + (dir / "a") + " --quiet");
  ASSERT_EQ(blank.exit_code, 0) << blank.output;
  EXPECT_TRUE(fs::exists(dir / "a/overlay.mp4"));
  const auto none = test::RunPlcr("video --keypoints " + (dir / "s/openpose") + " --out " + (dir / "b") +
                                  " --no-video --csv-layout wide --quiet");
  ASSERT_EQ(none.exit_code, 0) << none.output;
  EXPECT_FALSE(fs::exists(dir / "b/overlay.mp4"));
  const auto rows = ReadCsv(dir / "b/trajectories.csv");
  EXPECT_EQ(rows.size(), 1u + 12u);
  EXPECT_EQ(rows[0].size(), 5u + 4u * kNumJoints);
  const auto missing = test::RunPlcr("video --keypoints " + (dir / "nothing") + " --out " + (dir / "c"));
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("nothing"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "c/summary.json"));
}

}  // namespace
}  // namespace plcr

namespace plcr {
namespace {

TEST(VideoPipeline, SigintClosesCompleteOutputsAndExitsWithItsOwnCode) {
  test::TempDir dir;
  ASSERT_EQ(test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") +
                          " --stride 1 --frames 40 --width 320 "
                          "--height 240 --out " +
                          (dir / "s"))
                .exit_code,
            0);
  // A long job: the 40 keypoint frames repeated as 4000 (same files under new numbers), no video.
  fs::create_directories(dir / "long");
  for (int i = 0; i < 4000; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "long_%012d_keypoints.json", i);
    char source[64];
    std::snprintf(source, sizeof source, "synth_%012d_keypoints.json", i % 40);
    fs::copy_file(dir / ("s/openpose/" + std::string(source)), dir / ("long/" + std::string(name)));
  }
  const std::string keypoints = dir / "long", out = dir / "out", log_path = dir / "log";
  const pid_t pid = test::SpawnPlcr({"video", "--keypoints", keypoints, "--out", out, "--fps", "30"}, log_path);
  ASSERT_GT(pid, 0);
  // Wait until it is writing (the CSV's temporary file exists), then interrupt.
  const fs::path csv_temporary = dir / ("out/trajectories.csv.tmp-" + std::to_string(pid));
  for (int i = 0; i < 500 && !fs::exists(csv_temporary); ++i) ::usleep(20000);
  ::usleep(300000);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 5);  // kExitInterrupted
  ASSERT_TRUE(fs::exists(dir / "out/summary.json"));
  std::ifstream in(dir / "out/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["status"], "interrupted");
  const int frames = j["timing"]["frames"];
  EXPECT_GT(frames, 0);
  EXPECT_LT(frames, 4000);
  // The overlay is playable and has exactly the frames written; the CSV has their rows.
  auto reader = VideoReader::Open(dir / "out/overlay.mp4");
  Image frame;
  int decoded = 0;
  while (reader->Read(&frame)) ++decoded;
  EXPECT_EQ(decoded, frames);
  EXPECT_EQ(ReadCsv(dir / "out/trajectories.csv").size(), 1u + static_cast<size_t>(frames) * kNumJoints);
  EXPECT_TRUE(fs::exists(dir / "out/track_0.bvh"));
  std::ifstream log(dir / "log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("interrupted"), std::string::npos) << text;
}

// Keypoints for 8 frames more than the video: a run to the end counts them
// beyond the video; a run interrupted after a few frames does not (it never
// saw where the video ends), in summary.json and in the warnings.
TEST(VideoPipeline, AnInterruptedRunClaimsNoKeypointFramesBeyondTheVideo) {
  test::TempDir dir;
  ASSERT_EQ(test::RunPlcr("synth --bvh " + test::TestData("cmu_16_01_head.bvh") +
                          " --stride 1 --frames 20 --width 160 "
                          "--height 120 --out " +
                          (dir / "s"))
                .exit_code,
            0);
  auto reader = VideoReader::Open(dir / "s/video.mp4");
  Image image;
  int video_frames = 0;
  while (reader->Read(&image)) ++video_frames;
  ASSERT_GT(video_frames, 12);
  const int extra = 8;
  for (int i = video_frames; i < video_frames + extra; ++i) {
    char source[64], name[64];
    std::snprintf(source, sizeof source, "synth_%012d_keypoints.json", i - video_frames);
    std::snprintf(name, sizeof name, "synth_%012d_keypoints.json", i);
    fs::copy_file(dir / ("s/openpose/" + std::string(source)), dir / ("s/openpose/" + std::string(name)));
  }
  VideoOptions o;
  o.keypoints = dir / "s/openpose";
  o.video = dir / "s/video.mp4";
  o.write_video = false;
  o.threads = 1;
  o.out_dir = dir / "whole";
  o.cancel = CancelToken();
  const VideoSummary whole = RunVideoPipeline(o);
  EXPECT_FALSE(whole.interrupted);
  EXPECT_EQ(whole.keypoint_frames_beyond_video, extra);
  auto mentions_beyond = [](const VideoSummary& s) {
    for (const std::string& w : s.warnings)
      if (w.find("beyond the video") != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(mentions_beyond(whole));

  o.out_dir = dir / "stopped";
  o.cancel = CancelToken();
  const CancelToken cancel = o.cancel;
  const VideoSummary stopped = RunVideoPipeline(o, [&cancel](int done, int, double) {
    if (done >= 3) cancel.Cancel();
  });
  EXPECT_TRUE(stopped.interrupted);
  EXPECT_LT(stopped.frames, video_frames);
  EXPECT_EQ(stopped.keypoint_frames_beyond_video, 0);
  EXPECT_FALSE(mentions_beyond(stopped));
  std::ifstream in(dir / "stopped/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["status"], "interrupted");
  EXPECT_EQ(j["input"]["keypoint_frames_beyond_video"], 0);
  EXPECT_EQ(j["input"]["video_truncated"], false);
}

// Frames are reconstructed in parallel (no warm start): the output must not
// depend on the threads, and the smoothing must still run in frame order.
TEST(VideoPipeline, ParallelFramesAreSmoothedInFrameOrder) {
  test::TempDir dir;
  ASSERT_EQ(test::RunPlcr("synth --bvh " + test::TestData("cmu_16_01_head.bvh") +
                          " --stride 1 --frames 24 --width 320 "
                          "--height 240 --out " +
                          (dir / "s"))
                .exit_code,
            0);
  auto run = [&](const std::string& out, const std::string& extra) {
    const auto r = test::RunPlcr("video --keypoints " + (dir / "s/openpose") + " --out " + (dir / out) +
                                 " --no-video --csv-layout wide --fps 30 --frame view --quiet " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return ReadCsv(dir / (out + "/trajectories.csv"));
  };
  const auto one = run("one", "--cold --threads 1");
  const auto many = run("many", "--cold --threads 4 --max-frames-in-flight 8");
  ASSERT_EQ(one.size(), 1u + 24u);
  EXPECT_EQ(one, many);
  // The smoothed output is the One Euro filter (the defaults: 3 Hz, beta
  // 0.05) run over the raw output frame after frame.
  const auto raw = run("raw", "--cold --threads 4 --smooth false");
  ASSERT_EQ(raw.size(), one.size());
  std::array<OneEuroFilter, kPoseDim> filters;
  for (auto& f : filters) f = OneEuroFilter({3.0, 0.05, 1.0});
  int compared = 0;
  for (size_t row = 1; row < raw.size(); ++row) {
    ASSERT_EQ(raw[row][0], one[row][0]);  // the same frame
    ASSERT_EQ(raw[row][3], "ok") << "frame " << raw[row][0];
    for (int l = 0; l < kNumJoints; ++l)
      for (int a = 0; a < 3; ++a) {
        const double filtered = filters[3 * l + a].Filter(std::stod(raw[row][5 + 4 * l + a]), 1.0 / 30);
        EXPECT_NEAR(std::stod(one[row][5 + 4 * l + a]), filtered, 2e-3) << "frame " << raw[row][0] << " joint " << l;
        ++compared;
      }
  }
  EXPECT_EQ(compared, 24 * kPoseDim);
  // The warm start (the default: frames one at a time) says so; it gives the
  // same output on one thread and on four (a frame's runs in parallel).
  const auto warm = run("warm", "--threads 1");
  EXPECT_EQ(run("warm4", "--threads 4"), warm);
  EXPECT_EQ(warm.size(), one.size());
  std::ifstream in(dir / "warm/summary.json");
  const auto summary = nlohmann::json::parse(in);
  EXPECT_EQ(summary["options"]["warm_start"], true);
  std::ifstream cold_in(dir / "one/summary.json");
  EXPECT_EQ(nlohmann::json::parse(cold_in)["options"]["warm_start"], false);
}

}  // namespace
}  // namespace plcr

namespace plcr {
namespace {

TEST(VideoPipeline, TheBundledSample) {
  const std::string sample = std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30";
  test::TempDir dir;
  const auto run = test::RunPlcr("video --keypoints " + sample + "/openpose --video " + sample + "/video.mp4 --out " +
                                 (dir / "out") + " --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  auto input = VideoReader::Open(sample + "/video.mp4");
  auto output = VideoReader::Open(dir / "out/overlay.mp4");
  EXPECT_EQ(output->info().width, input->info().width);
  EXPECT_EQ(output->info().height, input->info().height);
  EXPECT_NEAR(output->info().fps, 30.0, 1e-6);
  Image frame;
  int frames = 0;
  while (output->Read(&frame)) ++frames;
  EXPECT_EQ(frames, 150);
  EXPECT_EQ(ReadCsv(dir / "out/trajectories.csv").size(), 1u + 150u * kNumJoints);
  EXPECT_EQ(ReadBvh(dir / "out/track_0.bvh").frames.size(), 150u);
}

}  // namespace
}  // namespace plcr
