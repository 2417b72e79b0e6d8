// The words the user meets, through the plcr executable (README "Bad
// inputs"): a bundled model's name and a path told apart, options outside
// their range refused naming the option and the range, confidences above 1
// clamped and counted, SIGINT on plcr lift, a second signal on plcr video, no
// BVH for a track without a reconstructed frame, counts in the right number,
// no "-0.0000" in the outputs.
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace plcr {
namespace {

namespace fs = std::filesystem;

void Expect(const test::CommandResult& r, int code, std::initializer_list<std::string> parts) {
  EXPECT_EQ(r.exit_code, code) << r.output;
  for (const std::string& part : parts)
    EXPECT_NE(r.output.find(part), std::string::npos) << "missing '" << part << "' in: " << r.output;
}

nlohmann::json Summary(const std::string& out) { return nlohmann::json::parse(test::ReadFile(out + "/summary.json")); }

// The long CSV rows of one standing figure at dx (moving 0.5 px a frame): its
// first `joints` joints, of confidence 0.9 but the waist's, `waist_confidence`.
std::string Figure(int frame, int track, double dx = 0, const std::string& waist_confidence = "0.9", int joints = 18) {
  static const double kJoints[18][2] = {{100, 150}, {100, 130}, {100, 110}, {100, 90},  {100, 75},  {100, 60},
                                        {85, 95},   {80, 120},  {78, 145},  {115, 95},  {120, 120}, {122, 145},
                                        {92, 150},  {92, 185},  {92, 220},  {108, 150}, {108, 185}, {108, 220}};
  static const char* const kNames[18] = {"waist",      "spine",   "chest",   "neck",       "head",    "head_top",
                                         "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow", "l_wrist",
                                         "r_hip",      "r_knee",  "r_ankle", "l_hip",      "l_knee",  "l_ankle"};
  std::ostringstream rows;
  for (int j = 0; j < joints; ++j)
    rows << frame << "," << track << "," << kNames[j] << "," << kJoints[j][0] + dx + 0.5 * frame << "," << kJoints[j][1]
         << "," << (j == 0 ? waist_confidence : std::string("0.9")) << "\n";
  return rows.str();
}

std::string WriteCsv(const std::string& path, const std::string& rows) {
  std::ofstream(path) << "frame,track,joint,x,y,confidence\n" << rows;
  return path;
}

// --model NAME is the bundled model even when the working folder has a file
// or a folder of that name; ./NAME (a '/') or NAME.plcr is the path.
TEST(ModelNames, ABundledNameWinsOverAFileOfThatNameAndAPathOverTheName) {
  test::TempDir dir;
  const std::string plcr = PLCR_BINARY;
  fs::create_directories(dir / "with_folder/default");
  fs::create_directories(dir / "with_file");
  const std::string bundled = std::string(PLCR_SOURCE_DIR) + "/models";
  fs::copy_file(bundled + "/wide-research.plcr", dir / "with_file/default");
  fs::copy_file(bundled + "/wide-research.plcr", dir / "with_file/mine.plcr");
  const auto name_of = [](const std::string& info) {
    std::smatch m;
    return std::regex_search(info, m, std::regex("\nname +([^\n]+)")) ? m[1].str() : std::string("?");
  };
  // The name: the bundled default, whatever ./default is.
  const auto folder = test::RunShell("cd " + (dir / "with_folder") + " && " + plcr + " model info default");
  ASSERT_EQ(folder.exit_code, 0) << folder.output;
  EXPECT_EQ(name_of(folder.output), "default") << folder.output;
  const auto file = test::RunShell("cd " + (dir / "with_file") + " && " + plcr + " model info default");
  ASSERT_EQ(file.exit_code, 0) << file.output;
  EXPECT_EQ(name_of(file.output), "default") << file.output;
  // A path: the file.
  const auto path = test::RunShell("cd " + (dir / "with_file") + " && " + plcr + " model info ./default");
  ASSERT_EQ(path.exit_code, 0) << path.output;
  EXPECT_EQ(name_of(path.output), "wide-research") << path.output;
  const auto extension = test::RunShell("cd " + (dir / "with_file") + " && " + plcr + " model info mine.plcr");
  ASSERT_EQ(extension.exit_code, 0) << extension.output;
  EXPECT_EQ(name_of(extension.output), "wide-research") << extension.output;
  // A path to a folder is a path: refused as what it is, not taken for the bundled model.
  Expect(test::RunShell("cd " + (dir / "with_folder") + " && " + plcr + " model info ./default"), 2, {"./default"});
  // plcr lift resolves the same way (one frame: quick).
  const std::string input = WriteCsv(dir / "in.csv", Figure(0, 0));
  const auto lift = test::RunShell("cd " + (dir / "with_folder") + " && " + plcr + " lift --input " + input +
                                   " --output " + (dir / "out.csv") + " --model default --quiet");
  EXPECT_EQ(lift.exit_code, 0) << lift.output;
  // The rule is in --help.
  Expect(test::RunPlcr("video --help"), 0, {"./default"});
}

// Options outside their range: exit 3 before any work, naming the option and
// the range (and a value that only CLI11 would read as true).
TEST(OptionRanges, ValuesOutsideTheRangeAreRefusedNamingTheOption) {
  test::TempDir dir;
  const std::string input = WriteCsv(dir / "in.csv", Figure(0, 0));
  const std::string video = "video -k " + input + " --no-video --out " + (dir / "v") + " ";
  Expect(test::RunPlcr(video + "--focal-px 1e300"), 3, {"--focal-px", "1e+300", "1e+06"});
  Expect(test::RunPlcr(video + "--focal-px -5"), 3, {"--focal-px"});
  Expect(test::RunPlcr(video + "--canvas 0x0"), 3, {"--canvas", "0x0", "3840"});
  Expect(test::RunPlcr(video + "--canvas 640x0"), 3, {"--canvas"});
  Expect(test::RunPlcr(video + "--perspective 2"), 3, {"--perspective", "'2'", "true or false"});
  Expect(test::RunPlcr(video + "--ground -1"), 3, {"--ground"});
  Expect(test::RunPlcr(video + "--max-frames-in-flight 100000000"), 3, {"--max-frames-in-flight", "1024"});
  Expect(test::RunPlcr(video + "--one-euro-beta 1e300"), 3, {"--one-euro-beta"});
  Expect(test::RunPlcr("train --data " + (dir / "none") + " --skeleton-per-rig 7"), 3, {"--skeleton-per-rig"});
  EXPECT_FALSE(fs::exists(dir / "v"));
  // In range, they are taken (the run then goes on, here to its end).
  Expect(test::RunPlcr(video + "--perspective false --focal-px 800 --canvas 640x480 --quiet"), 0, {});
}

// plcr eval --protocol sequence refuses what it cannot do before reading any data.
TEST(OptionRanges, TheSequenceProtocolSaysWhatItNeeds) {
  const std::string eval = "eval --protocol sequence --data /nonexistent ";
  Expect(test::RunPlcr(eval), 3, {"--test-data", "--protocol sequence needs the set to test on"});
  Expect(test::RunPlcr(eval + "--test-data /nonexistent --shard 0/2"), 3, {"--shard", "not sharded"});
  Expect(test::RunPlcr(eval + "--test-data /nonexistent --clip-frames 2"), 3, {"--clip-frames", "[3, 100000]"});
  Expect(test::RunPlcr(eval + "--test-data /nonexistent --clips-per-trial 0"), 3, {"--clips-per-trial"});
  Expect(test::RunPlcr(eval + "--test-data /nonexistent --methods default,sparse"), 3, {"--methods", "one method"});
}

// A confidence above 1 (AlphaPose writes 1.05) is clamped to 1 and counted:
// a warning naming the file, line and value, input.confidences_clamped, and
// the same poses as with 1.
TEST(Confidences, AboveOneAreClampedToOneAndCounted) {
  test::TempDir dir;
  std::string five, one;
  for (int f = 0; f < 6; ++f) {
    five += Figure(f, 0, 0, f == 2 ? "5.0" : "0.9");
    one += Figure(f, 0, 0, f == 2 ? "1" : "0.9");
  }
  const std::string csv_five = WriteCsv(dir / "five.csv", five), csv_one = WriteCsv(dir / "one.csv", one);
  // Line 1 is the header, frame 2's waist the 2 * 18 + 1st row.
  const auto video = test::RunPlcr("video -k " + csv_five + " --no-video --out " + (dir / "v"));
  Expect(video, 0,
         {"plcr: warning: " + csv_five + ": 1 keypoint confidence above 1 clamped to 1 (first: " + csv_five +
              ":38: column 'confidence': 5.0)",
          ", 1 track,", "0 failed frames"});
  EXPECT_EQ(Summary(dir / "v")["input"]["confidences_clamped"], 1);
  const auto lift_five = test::RunPlcr("lift -i " + csv_five + " -o " + (dir / "five_3d.csv"));
  Expect(lift_five, 0, {"1 keypoint confidence above 1 clamped to 1", "6 frames in 1 track,"});
  Expect(test::RunPlcr("lift -i " + csv_one + " -o " + (dir / "one_3d.csv") + " --quiet"), 0, {});
  EXPECT_EQ(test::ReadFile(dir / "five_3d.csv"), test::ReadFile(dir / "one_3d.csv"));
  // No value is printed as "-0.0000" (its sign is rounding noise).
  const std::regex negative_zero("(^|,)-0\\.0+(,|$)");
  for (const std::string& path : {dir / "five_3d.csv", dir / "v/trajectories.csv"}) {
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);)
      EXPECT_FALSE(std::regex_search(line, negative_zero)) << path << ": " << line;
  }
}

// plcr lift on SIGINT: stops after the frames in hand, exit 5, writes nothing.
TEST(Signals, LiftStopsCleanlyOnSigint) {
  test::TempDir dir;
  std::string rows;
  for (int f = 0; f < 3000; ++f) rows += Figure(f, 0);
  const std::string input = WriteCsv(dir / "long.csv", rows), output = dir / "out.csv", log_path = dir / "log";
  const pid_t pid = test::SpawnPlcr({"lift", "-i", input, "-o", output, "--threads", "1"}, log_path);
  ASSERT_GT(pid, 0);
  ::usleep(700000);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const std::string log = test::ReadFile(log_path);
  ASSERT_TRUE(WIFEXITED(status)) << log;
  EXPECT_EQ(WEXITSTATUS(status), 5) << log;
  EXPECT_NE(log.find("lift: interrupted after "), std::string::npos) << log;
  EXPECT_NE(log.find("of 3000 frames"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(output));
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find("out.csv"), std::string::npos) << e.path();
}

// plcr video: the first SIGINT finishes the frames in flight (here 600 people a
// frame, seconds of work), and a SIGTERM right after it is the same stop; a
// second one half a second later ends the run at once, exit 130, and leaves
// no temporary file.
TEST(Signals, ASecondSignalEndsPlcrVideoAtOnce) {
  test::TempDir dir;
  std::string rows;
  for (int f = 0; f < 4; ++f)
    for (int t = 0; t < 600; ++t) rows += Figure(f, t, 60.0 * t);
  const std::string input = WriteCsv(dir / "crowd.csv", rows), out = dir / "out", log_path = dir / "log";
  const pid_t pid =
      test::SpawnPlcr({"video", "-k", input, "--out", out, "--no-video", "--cold", "--threads", "1"}, log_path);
  ASSERT_GT(pid, 0);
  // The CSV's header is written once the input is read; then the first
  // frame is in flight (with one thread the stop finishes that frame: 600
  // people, seconds of work).
  const fs::path csv_temporary = out + "/trajectories.csv.tmp-" + std::to_string(pid);
  for (int i = 0; i < 3000 && !fs::exists(csv_temporary); ++i) ::usleep(10000);
  ASSERT_TRUE(fs::exists(csv_temporary)) << test::ReadFile(log_path);
  ::usleep(200000);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  ::usleep(50000);  // a signal this soon after the first is the same stop (a job-wide signal and a forwarded one)
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  ::usleep(700000);
  ASSERT_EQ(::waitpid(pid, nullptr, WNOHANG), 0) << "the first signal alone ended the run: no test of the second";
  const auto second = std::chrono::steady_clock::now();
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - second).count();
  const std::string log = test::ReadFile(log_path);
  ASSERT_TRUE(WIFEXITED(status)) << log;
  EXPECT_EQ(WEXITSTATUS(status), 130) << log;
  EXPECT_LT(seconds, 1.0) << log;
  EXPECT_NE(log.find("stopped at once by a second signal"), std::string::npos) << log;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.find(".tmp-") == std::string::npos && name.find(".part") == std::string::npos) << name;
  }
}

// A track none of whose frames could be reconstructed (2 joints a frame) gets
// no BVH of the rest pose, and summary.json says why; the other track's is written.
TEST(Outputs, ATrackWithoutAReconstructedFrameGetsNoBvh) {
  test::TempDir dir;
  std::string rows;
  for (int f = 0; f < 6; ++f) rows += Figure(f, 0) + Figure(f, 1, 200, "0.9", 2);
  const std::string input = WriteCsv(dir / "in.csv", rows);
  const auto r = test::RunPlcr("video -k " + input + " --no-video --out " + (dir / "v"));
  Expect(r, 0, {"2 tracks", "track 1: no frame could be reconstructed, so no track_1.bvh"});
  const nlohmann::json j = Summary(dir / "v");
  EXPECT_EQ(j["tracks"]["1"]["failed_frames"], 6);
  EXPECT_EQ(j["tracks"]["0"]["failed_frames"], 0);
  EXPECT_TRUE(fs::exists(dir / "v/track_0.bvh"));
  EXPECT_FALSE(fs::exists(dir / "v/track_1.bvh"));
  bool noted = false;
  for (const auto& note : j["notes"]) noted |= note.get<std::string>().find("no track_1.bvh") != std::string::npos;
  EXPECT_TRUE(noted) << j["notes"];
}

}  // namespace
}  // namespace plcr
