// plcr video on the videos a phone, a screen recorder or a broadcast gives
// (a display matrix, a variable frame rate, a change of resolution, damage),
// the mismatches between keypoints and video printed as warnings, and the
// messages of options and inputs (issue 13, items 10-16), each through the
// executable.
#include "../common/test_util.h"

#include "video/video_io.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;

std::string Fixture(const std::string& name) { return test::TestData("video/" + name); }
std::string Sample(const std::string& name) { return std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30/" + name; }

nlohmann::json Summary(const std::string& out) {
  std::ifstream in(out + "/summary.json");
  return nlohmann::json::parse(in);
}

// A standing figure (18 joints, long CSV rows), scaled and moved.
std::string Figure(int frame, double scale, double dx, double dy) {
  static const char* const kJoints[18] = {"waist",      "spine",   "chest",   "neck",       "head",    "head_top",
                                          "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow", "l_wrist",
                                          "r_hip",      "r_knee",  "r_ankle", "l_hip",      "l_knee",  "l_ankle"};
  static const double kXy[18][2] = {{0, 0},     {0, -20},   {0, -40},  {0, -60},  {0, -75},  {0, -90},
                                    {-15, -55}, {-20, -30}, {-22, -5}, {15, -55}, {20, -30}, {22, -5},
                                    {-8, 0},    {-8, 35},   {-8, 70},  {8, 0},    {8, 35},   {8, 70}};
  std::ostringstream rows;
  for (int l = 0; l < 18; ++l)
    rows << frame << ",0," << kJoints[l] << "," << dx + scale * kXy[l][0] << "," << dy + scale * kXy[l][1] << ",0.9\n";
  return rows.str();
}

std::string FigureCsv(const std::string& path, int frames, double scale, double dx, double dy) {
  std::ofstream out(path);
  out << "frame,track,joint,x,y,confidence\n";
  for (int f = 0; f < frames; ++f) out << Figure(f, scale, dx, dy);
  return path;
}

// The trajectories.csv rows: frame -> time_s (track 0, any joint).
std::map<int, double> TimesOf(const std::string& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::map<int, double> times;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string frame, time;
    std::getline(row, frame, ',');
    std::getline(row, time, ',');
    times[std::stoi(frame)] = std::stod(time);
  }
  return times;
}

int CountOf(const std::string& text, const std::string& part) {
  int n = 0;
  for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

// A phone video stored 64x48 with "rotate=90": processed as shown, 48x64,
// so keypoints in the shown picture fall inside it and the overlay is upright.
TEST(VideoInputs, DisplayMatrixIsApplied) {
  test::TempDir dir;
  // Inside 48x64 (x 13..35, y 11..61), outside 64x48 (y > 50).
  const std::string csv = FigureCsv(dir / "k.csv", 10, 0.3, 24, 39);
  const auto r =
      test::RunPlcr("video -k " + csv + " --video " + Fixture("rotate90_64x48.mp4") + " --out " + (dir / "o"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  const auto s = Summary(dir / "o");
  EXPECT_EQ(s["input"]["width"], 48);
  EXPECT_EQ(s["input"]["height"], 64);
  EXPECT_EQ(s["input"]["rotation_degrees"], 270);
  EXPECT_EQ(s["input"]["keypoints_outside_frame"], false);
  auto overlay = VideoReader::Open(dir / "o/overlay.mp4");
  EXPECT_EQ(overlay->info().rotation_degrees, 0);
  EXPECT_EQ(overlay->info().width, 48);
  EXPECT_EQ(overlay->info().height, 64);
}

// Variable frame rate: time_s is each frame's own presentation time, and the
// overlay keeps the video's timing (it does not drift).
TEST(VideoInputs, VariableFrameRateKeepsTheTimestamps) {
  test::TempDir dir;
  const std::string csv = FigureCsv(dir / "k.csv", 30, 0.2, 32, 24);
  const auto r = test::RunPlcr("video -k " + csv + " --video " + Fixture("vfr_30frames.mp4") + " --out " + (dir / "o"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::map<int, double> times = TimesOf(dir / "o/trajectories.csv");
  ASSERT_EQ(times.size(), 30u);
  for (const auto& [frame, t] : times) {
    const double expected = frame < 15 ? frame / 30.0 : 0.5 + (frame - 15) * 0.1;
    EXPECT_NEAR(t, expected, 1e-3) << "frame " << frame;
  }
  auto overlay = VideoReader::Open(dir / "o/overlay.mp4");
  Image image;
  int n = 0;
  while (overlay->Read(&image)) {
    EXPECT_NEAR(overlay->frame_time_seconds(), times.at(n), 2e-3) << "overlay frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 30);
}

// A resolution change: the frames after it are scaled to the first size (the
// overlay shows them, not grey), and a warning on stderr names the frame.
TEST(VideoInputs, ResolutionChangeIsScaledAndWarned) {
  test::TempDir dir;
  const std::string csv = FigureCsv(dir / "k.csv", 9, 0.2, 32, 24);
  const std::string video = Fixture("size_change_64x48_96x72.ts");
  const auto r = test::RunPlcr("video -k " + csv + " --video " + video + " --out " + (dir / "o") + " --panel side");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("plcr: warning: " + video + ": the picture size changes at frame 4 (64x48 to 96x72)"),
            std::string::npos)
      << r.output;
  const auto s = Summary(dir / "o");
  EXPECT_EQ(s["status"], "complete");
  ASSERT_TRUE(s.contains("warnings")) << s.dump(2);
  auto overlay = VideoReader::Open(dir / "o/overlay.mp4");
  Image image;
  int blue = 0, n = 0;
  while (overlay->Read(&image)) {
    // The video part of the side-by-side overlay, left of the 3D panel.
    const uint8_t* p = image.row(image.height - 4) + 3 * 4;
    if (p[0] > 150 && p[1] < 90 && p[2] < 90) ++blue;
    ++n;
  }
  EXPECT_EQ(n, 9);
  EXPECT_EQ(blue, 5) << "the 96x72 frames, scaled";
}

// Each mismatch prints one warning line on stderr (and is in summary.json).
TEST(VideoInputs, MismatchesAreWarnedOnStderr) {
  test::TempDir dir;
  const std::string video = Sample("video.mp4");  // 150 frames of 640x480
  {
    // Keypoint frames beyond the video.
    const std::string csv = FigureCsv(dir / "long.csv", 160, 1.5, 320, 240);
    const auto r = test::RunPlcr("video -k " + csv + " --video " + video + " --no-video --out " + (dir / "o1"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("plcr: warning: " + csv +
                            ": 10 keypoint frames (from frame 150) are beyond the video's "
                            "last frame (149): ignored"),
              std::string::npos)
        << r.output;
    EXPECT_EQ(CountOf(r.output, "warning"), 1) << r.output;
    EXPECT_EQ(Summary(dir / "o1")["warnings"].size(), 1u);
  }
  {
    // Keypoints from a larger video: outside the picture.
    const std::string csv = FigureCsv(dir / "big.csv", 20, 3, 900, 600);
    const auto r = test::RunPlcr("video -k " + csv + " --video " + video + " --no-video --out " + (dir / "o2"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("plcr: warning: " + csv + ": the keypoints reach"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("outside the 640x480 video"), std::string::npos) << r.output;
  }
  {
    // A one-frame video (a still image) for 20 keypoint frames.
    const std::string still = dir / "still.mp4";
    {
      auto writer = VideoWriter::Open(still, 640, 480, 25);
      writer->Write(Image(640, 480));
      writer->Close();
    }
    const std::string csv = FigureCsv(dir / "k.csv", 20, 1.5, 320, 240);
    const auto r = test::RunPlcr("video -k " + csv + " --video " + still + " --no-video --out " + (dir / "o3"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("plcr: warning: " + still + ": the video has a single frame (a still image?)"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("19 keypoint frames (from frame 1) are beyond"), std::string::npos) << r.output;
  }
  {
    // A video cut short.
    const std::string cut = dir / "cut.mp4";
    const std::string bytes = [&] {
      std::ifstream in(video, std::ios::binary);
      return std::string(std::istreambuf_iterator<char>(in), {});
    }();
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    const auto r =
        test::RunPlcr("video -k " + Sample("openpose") + " --video " + cut + " --no-video --out " + (dir / "o4"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("plcr: warning: " + cut + ": the video ends early"), std::string::npos) << r.output;
  }
}

// A damaged stream: libav's own lines never come first (or at all); what the
// decoder said is in our warning or our error, without its pointer.
TEST(VideoInputs, DecoderLinesDoNotReachStderr) {
  test::TempDir dir;
  const std::string video = Sample("video.mp4");
  std::string bytes;
  {
    std::ifstream in(video, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  int warned = 0;
  for (int trial = 0; trial < 4; ++trial) {
    std::string damaged = bytes;
    std::mt19937 rng(100 + trial);
    const size_t at = static_cast<size_t>(bytes.size() * (0.3 + 0.1 * trial));
    for (size_t i = 0; i < 400; ++i) damaged[at + i] = static_cast<char>(rng() & 0xff);
    const std::string path = dir / ("damaged" + std::to_string(trial) + ".mp4");
    std::ofstream(path, std::ios::binary) << damaged;
    const std::string out = dir / ("o" + std::to_string(trial));
    const auto r = test::RunPlcr("video -k " + Sample("openpose") + " --video " + path + " --no-video -q --out " + out);
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2) << r.output;
    EXPECT_EQ(r.output.find(" @ 0x"), std::string::npos) << r.output;
    EXPECT_TRUE(r.output.rfind("plcr: ", 0) == 0 || r.output.rfind("wrote ", 0) == 0) << "our line first: " << r.output;
    if (r.output.find("the decoder reported") != std::string::npos) ++warned;
    // A failed run's summary.json is valid JSON with the error.
    if (r.exit_code != 0) {
      EXPECT_EQ(Summary(out)["status"], "failed");
    }
  }
  EXPECT_GE(warned, 1);
}

// Bytes of an input quoted in a message are escaped, on stderr and in summary.json.
TEST(VideoInputs, RawBytesAreEscapedInMessages) {
  test::TempDir dir;
  fs::create_directories(dir / "k");
  std::ofstream(dir / "k/a_000000000000_keypoints.json", std::ios::binary) << "{\"people\": [\xff\xfe\x1b[2J]}";
  const auto r = test::RunPlcr("video -k " + (dir / "k") + " --out " + (dir / "o"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("\\xff"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\xff'), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\x1b'), std::string::npos) << r.output;
}

TEST(VideoInputs, MethodSpecErrorsSayWhatIsWrong) {
  test::TempDir dir;
  const std::string csv = FigureCsv(dir / "k.csv", 2, 1.5, 320, 240);
  struct Case {
    std::string method, message;
  };
  for (const Case& c :
       {Case{"plcr:E=abc", "'plcr:E=abc': E=abc: expected a whole number"},
        Case{"plcr:E=2.7", "E=2.7: expected a whole number"}, Case{"plcr:E=0", "max_bases (E) must be >= 1, got 0"},
        Case{"plcr:nokey=1", "unknown key 'nokey'"}, Case{"plcr:limb=2", "limb=2: expected 0 or 1"},
        Case{"plcr:anchor=left", "anchor=left: expected topdown or all"},
        Case{"nope", "unknown method 'nope' (methods: plcr,"}}) {
    for (const std::string& command :
         {"lift -i " + csv + " -o " + (dir / "3d.csv"), "video --no-video -k " + csv + " --out " + (dir / "o")}) {
      const auto r = test::RunPlcr(command + " --method '" + c.method + "'");
      EXPECT_EQ(r.exit_code, 3) << command << ": " << r.output;
      EXPECT_NE(r.output.find(c.message), std::string::npos) << command << ": " << r.output;
    }
  }
  EXPECT_FALSE(fs::exists(dir / "3d.csv"));
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(VideoInputs, LiftChecksItsOptionsAndTakesWarmStartAsVideoDoes) {
  test::TempDir dir;
  const std::string csv = FigureCsv(dir / "k.csv", 3, 1.5, 320, 240);
  const std::string base = "lift -i " + csv + " -o " + (dir / "3d.csv");
  auto r = test::RunPlcr(base + " --threads -1");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  r = test::RunPlcr(base + " --min-confidence 2");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("--min-confidence: must be in [0, 1]"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "3d.csv"));
  // --warm-start is a flag in both commands (and takes =false).
  for (const std::string flag : {"--warm-start", "--warm-start=false", "--warm-start=true"}) {
    r = test::RunPlcr(base + " -q " + flag);
    EXPECT_EQ(r.exit_code, 0) << flag << ": " << r.output;
    r = test::RunPlcr("video --no-video -q -k " + csv + " --out " + (dir / "o") + " " + flag);
    EXPECT_EQ(r.exit_code, 0) << flag << ": " << r.output;
    EXPECT_EQ(Summary(dir / "o")["options"]["warm_start"], flag != "--warm-start=false") << flag;
  }
}

// Progress when stderr is a log, not a terminal: a line every --progress-interval seconds.
TEST(VideoInputs, LiftPrintsProgressIntoALog) {
  test::TempDir dir;
  const std::string csv = FigureCsv(dir / "k.csv", 300, 1.5, 320, 240);
  const auto r = test::RunPlcr("lift -i " + csv + " -o " + (dir / "3d.csv") + " --threads 1 --progress-interval 0.05");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GE(CountOf(r.output, "lift: "), 3) << r.output;  // progress lines and the summary
  EXPECT_NE(r.output.find("/300 frames, "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos) << "no terminal control in a log: " << r.output;
  const auto quiet = test::RunPlcr("lift -q -i " + csv + " -o " + (dir / "3d.csv") + " --progress-interval 0.05");
  EXPECT_EQ(quiet.output, "") << quiet.output;
}

// --out errors say why.
TEST(VideoInputs, OutputFolderErrorsGiveTheCause) {
  test::TempDir dir;
  const std::string csv = FigureCsv(dir / "k.csv", 2, 1.5, 320, 240);
  std::ofstream(dir / "afile") << "x";
  auto r = test::RunPlcr("video --no-video -k " + csv + " --out " + (dir / "afile"));
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find(dir / "afile" + ": exists and is not a folder"), std::string::npos) << r.output;
  r = test::RunPlcr("video --no-video -k " + csv + " --out " + (dir / "afile/sub/out"));
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("cannot create the output folder: " + (dir / "afile") + " is a file, not a folder"),
            std::string::npos)
      << r.output;
  r = test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") + " --frames 2 --out " + (dir / "afile"));
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("exists and is not a folder"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace plcr
