// What the commands write, through the plcr executable (README "Bad inputs"):
// an input among the outputs is refused, two runs on one folder do not mix,
// a reused folder keeps only this run's outputs, a full disk names every
// failed output and leaves no temporary file, zero frames make no overlay,
// and every option is checked before any work.
#include "skeleton/skeleton.h"
#include "video/video_io.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/mount.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

namespace plcr {
namespace {

namespace fs = std::filesystem;

std::string Sample(const std::string& name) { return std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30/" + name; }

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json Summary(const std::string& out) { return nlohmann::json::parse(Read(out + "/summary.json")); }

void Expect(const test::CommandResult& r, int code, std::initializer_list<std::string> parts) {
  EXPECT_EQ(r.exit_code, code) << r.output;
  for (const std::string& part : parts)
    EXPECT_NE(r.output.find(part), std::string::npos) << "missing '" << part << "' in: " << r.output;
}

// The files of a folder whose names look like temporaries (.part, .tmp-).
std::vector<std::string> Temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.find(".part") != std::string::npos || name.find(".tmp-") != std::string::npos) found.push_back(name);
  }
  return found;
}

// A small tmpfs at dir while it lives (needs root and mount rights).
class SmallDisk {
 public:
  SmallDisk(const std::string& dir, const char* size) : dir_(dir) {
    fs::create_directories(dir);
    mounted_ = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, size) == 0;
  }
  ~SmallDisk() {
    if (mounted_) ::umount(dir_.c_str());
  }
  bool mounted() const { return mounted_; }

 private:
  std::string dir_;
  bool mounted_ = false;
};

// --video DIR/overlay.mp4 --out DIR (also through "." and symbolic links, and
// --keypoints DIR/trajectories.csv; plcr lift with --output = --input) is
// refused before any work, naming both paths, and the input is untouched.
TEST(Outputs, AnInputAmongTheOutputsIsRefused) {
  test::TempDir dir;
  const std::string out = dir / "out";
  fs::create_directories(out);
  fs::copy_file(Sample("video.mp4"), out + "/overlay.mp4");
  const std::string video = Read(out + "/overlay.mp4");
  const std::string keypoints = " -k " + Sample("openpose");
  Expect(test::RunPlcr("video" + keypoints + " --video " + out + "/overlay.mp4 --out " + out), 3,
         {"--video", out + "/overlay.mp4", "--out " + out});
  Expect(test::RunPlcr("video" + keypoints + " --video " + out + "/./overlay.mp4 --out " + out + "/"), 3,
         {out + "/./overlay.mp4", out + "/overlay.mp4"});
  fs::create_symlink(out + "/overlay.mp4", dir / "link.mp4");
  Expect(test::RunPlcr("video" + keypoints + " --video " + (dir / "link.mp4") + " --out " + out), 3,
         {dir / "link.mp4", out + "/overlay.mp4"});
  fs::create_directory_symlink(out, dir / "out_link");
  Expect(test::RunPlcr("video" + keypoints + " --video " + out + "/overlay.mp4 --out " + (dir / "out_link")), 3,
         {out + "/overlay.mp4", "--out " + (dir / "out_link")});
  EXPECT_EQ(Read(out + "/overlay.mp4"), video) << "the input was overwritten";
  EXPECT_FALSE(fs::exists(out + "/trajectories.csv"));
  EXPECT_FALSE(fs::exists(out + "/summary.json"));

  const std::string csv = "frame,track,joint,x,y,confidence\n0,0,waist,100,150,0.9\n";
  std::ofstream(out + "/trajectories.csv") << csv;
  Expect(test::RunPlcr("video -k " + out + "/trajectories.csv --out " + out), 3,
         {"--keypoints", out + "/trajectories.csv"});
  EXPECT_EQ(Read(out + "/trajectories.csv"), csv);
  Expect(test::RunPlcr("lift --input " + out + "/trajectories.csv --output " + out + "/../out/trajectories.csv"), 3,
         {"--output", "--input"});
  EXPECT_EQ(Read(out + "/trajectories.csv"), csv);
}

// A folder another run holds: refused at once, naming the folder and that
// run's pid; two real runs on one folder: the second fails, the first's
// outputs are whole.
TEST(Outputs, ASecondRunOnTheSameFolderFailsAtOnce) {
  test::TempDir dir;
  const std::string out = dir / "out";
  fs::create_directories(out);
  {
    const int fd = ::open((out + "/.plcr.lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    const std::string pid = std::to_string(::getpid()) + "\n";
    ASSERT_EQ(::write(fd, pid.data(), pid.size()), static_cast<ssize_t>(pid.size()));
    const auto start = std::chrono::steady_clock::now();
    Expect(test::RunPlcr("video -k " + Sample("openpose") + " --no-video --out " + out), 4,
           {out, "in use by another plcr run", "pid " + std::to_string(::getpid())});
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 20.0);
    EXPECT_FALSE(fs::exists(out + "/trajectories.csv"));
    EXPECT_FALSE(fs::exists(out + "/summary.json"));
    ::close(fd);
  }
  // Two runs at once: the first (slowed down to a few seconds) holds the folder for its whole run.
  const std::string log = dir / "first.log";
  const pid_t first = ::fork();
  ASSERT_GE(first, 0);
  if (first == 0) {
    FILE* f = std::fopen(log.c_str(), "w");
    ::dup2(fileno(f), 1);
    ::dup2(fileno(f), 2);
    ::execl(PLCR_BINARY, PLCR_BINARY, "video", "-k", Sample("openpose").c_str(), "--video", Sample("video.mp4").c_str(),
            "--out", out.c_str(), "--threads", "1", "--preset", "medium", "--quiet", static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  const std::string holder = std::to_string(first) + "\n";
  for (int i = 0; i < 1000 && Read(out + "/.plcr.lock") != holder; ++i) ::usleep(10000);
  ASSERT_EQ(Read(out + "/.plcr.lock"), holder);
  const auto second = test::RunPlcr("video -k " + Sample("openpose") + " --no-video --csv-layout wide --out " + out);
  int status = 0;
  ASSERT_EQ(::waitpid(first, &status, 0), first);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << Read(log);
  Expect(second, 4, {out, "in use by another plcr run", "pid " + std::to_string(first)});
  // The first run's outputs only: a playable overlay of every frame, the long CSV.
  auto reader = VideoReader::Open(out + "/overlay.mp4");
  Image frame;
  int frames = 0;
  while (reader->Read(&frame)) ++frames;
  EXPECT_EQ(frames, 150);
  const std::string csv = Read(out + "/trajectories.csv");
  EXPECT_EQ(csv.rfind("frame,time_s,track,joint,", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 150 * 18);
  EXPECT_EQ(Summary(out)["status"], "complete");
  EXPECT_TRUE(Temporaries(out).empty());
}

// A reused --out: the outputs of an earlier run (and the temporaries of a
// killed one) are removed, other files are kept, and summary.json lists
// exactly what is there.
TEST(Outputs, AReusedFolderHoldsOnlyThisRunsOutputs) {
  test::TempDir dir;
  const std::string out = dir / "out";
  fs::create_directories(out + "/keep");
  for (int t = 1; t < 50; ++t) std::ofstream(out + "/track_" + std::to_string(t) + ".bvh") << "old";
  for (const char* name : {"overlay.mp4", "overlay.mp4.part", "overlay.mp4.part-99999", "trajectories.csv.part",
                           "trajectories.csv.tmp-99999", "summary.json.tmp-1", "track_3.bvh.tmp-42"})
    std::ofstream(out + "/" + name) << "old";
  std::ofstream(out + "/notes.txt") << "mine";
  std::ofstream(out + "/track_x.bvh") << "mine";
  Expect(test::RunPlcr("video -k " + Sample("openpose") + " --no-video --out " + out), 0, {"trajectories.csv"});
  EXPECT_FALSE(fs::exists(out + "/overlay.mp4")) << "an old overlay beside a new --no-video CSV";
  for (int t = 1; t < 50; ++t) EXPECT_FALSE(fs::exists(out + "/track_" + std::to_string(t) + ".bvh")) << t;
  EXPECT_TRUE(Temporaries(out).empty()) << Temporaries(out).front();
  EXPECT_EQ(Read(out + "/notes.txt"), "mine");
  EXPECT_EQ(Read(out + "/track_x.bvh"), "mine");
  EXPECT_TRUE(fs::is_directory(out + "/keep"));
  const nlohmann::json summary = Summary(out);
  std::set<std::string> listed;
  for (const auto& name : summary["outputs"]) listed.insert(name.get<std::string>());
  listed.insert("summary.json");
  std::set<std::string> present;
  for (const auto& e : fs::directory_iterator(out)) present.insert(e.path().filename().string());
  for (const char* other : {"notes.txt", "track_x.bvh", "keep", ".plcr.lock"}) present.erase(other);
  EXPECT_EQ(listed, present);
}

// A full disk while the CSV is written: the error names trajectories.csv, no
// temporary file is left, and summary.json says "failed" with the error.
// plcr synth on a full disk leaves nothing of its own behind.
TEST(Outputs, AFullDiskNamesTheOutputAndLeavesNoTemporaries) {
  test::TempDir dir;
  {
    SmallDisk disk(dir / "tiny", "size=100k");
    if (!disk.mounted()) GTEST_SKIP() << "cannot mount a small tmpfs here (needs root and mount rights)";
    const std::string out = dir / "tiny/out";
    const auto r = test::RunPlcr("video -k " + Sample("openpose") + " --no-video --out " + out + " --quiet");
    Expect(r, 4, {out + "/trajectories.csv", "No space left on device"});
    EXPECT_TRUE(Temporaries(out).empty()) << Temporaries(out).front();
    EXPECT_FALSE(fs::exists(out + "/trajectories.csv"));
    ASSERT_TRUE(fs::exists(out + "/summary.json")) << "summary.json fits once the CSV's temporary file is gone";
    const nlohmann::json j = Summary(out);
    EXPECT_EQ(j["status"], "failed");
    EXPECT_NE(j["error"].get<std::string>().find("trajectories.csv"), std::string::npos) << j["error"];
    for (const auto& name : j["outputs"]) EXPECT_TRUE(fs::exists(out + "/" + name.get<std::string>())) << name;
  }
  {
    SmallDisk disk(dir / "tiny2", "size=100k");
    ASSERT_TRUE(disk.mounted());
    const std::string out = dir / "tiny2/s";
    const auto r = test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") +
                                 " --stride 1 --frames 40 --width 640 --height 480 --crf 0 --out " + out);
    Expect(r, 4, {"No space left on device"});
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(out)) left.push_back(e.path().filename().string());
    std::sort(left.begin(), left.end());
    EXPECT_EQ(left, std::vector<std::string>{".plcr.lock"}) << "half-written: " << left.back();
  }
}

// Zero frames (a header-only CSV): no overlay.mp4 (an MP4 without a video
// stream does not play), said so; every output claimed exists.
TEST(Outputs, ZeroFramesMakeNoOverlay) {
  test::TempDir dir;
  std::ofstream(dir / "empty.csv") << "frame,track,joint,x,y,confidence\n";
  const std::string out = dir / "out";
  const auto r = test::RunPlcr("video -k " + (dir / "empty.csv") + " --out " + out);
  Expect(r, 0, {"no frames, so no overlay.mp4"});
  EXPECT_EQ(r.output.find(" overlay.mp4 "), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/overlay.mp4"));
  EXPECT_TRUE(Temporaries(out).empty()) << Temporaries(out).front();
  const nlohmann::json j = Summary(out);
  for (const auto& name : j["outputs"]) {
    EXPECT_NE(name, "overlay.mp4");
    EXPECT_TRUE(fs::exists(out + "/" + name.get<std::string>())) << name;
  }
}

// Every option of every command is checked before any work, and a refused
// command leaves nothing behind.
TEST(Outputs, OptionsAreCheckedBeforeAnyWork) {
  test::TempDir dir;
  fs::create_directories(dir / "a_dir");
  const std::string missing = dir / "no_such_data";
  // plcr video: --fps whose BVH frame time is over an hour.
  Expect(test::RunPlcr("video -k " + Sample("openpose") + " --fps 0.0001 --out " + (dir / "v")), 3,
         {"--fps", "0.0001"});
  EXPECT_FALSE(fs::exists(dir / "v"));
  // plcr train --out DIR: refused before the data is read (so not exit 2 on the missing data).
  Expect(test::RunPlcr("train --data " + missing + " --out " + (dir / "a_dir")), 4, {dir / "a_dir", "is a directory"});
  // plcr synth: a size the encoder refuses, before the folder is made.
  Expect(test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") + " --width 100000 --out " + (dir / "s")),
         3, {"--width", "100000"});
  EXPECT_FALSE(fs::exists(dir / "s"));
  Expect(test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") + " --drop 2 --out " + (dir / "s")), 3,
         {"--drop"});
  EXPECT_FALSE(fs::exists(dir / "s"));
  // plcr lift: the output before the input is read.
  Expect(test::RunPlcr("lift --input " + missing + " --output " + (dir / "a_dir")), 4,
         {dir / "a_dir", "is a directory"});
  Expect(test::RunPlcr("lift --input " + missing + " --output " + (dir / "x.csv") + " --threads -1"), 3, {"--threads"});
  // plcr bench and eval: options and outputs before the model and the data.
  Expect(test::RunPlcr("bench --data " + missing + " --mode bogus"), 3, {"--mode", "bogus"});
  Expect(test::RunPlcr("bench --data " + missing + " --mode sequence --method bogus"), 3, {"--method", "bogus"});
  Expect(test::RunPlcr("eval --data " + missing + " --json " + (dir / "a_dir")), 4, {dir / "a_dir", "is a directory"});
}

// --export trc: an OpenSim TRC per track beside (or instead of) the BVH, its
// markers the CSV's world coordinates in mm; an unknown export is refused.
TEST(Outputs, ExportWritesTrcMarkersThatAreTheCsvsJointsInMillimetres) {
  test::TempDir dir;
  const std::string out = dir / "v";
  auto r = test::RunPlcr("video -q --no-video --export bvh,trc -k " + Sample("openpose") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out + "/track_0.bvh"));
  ASSERT_TRUE(fs::exists(out + "/track_0.trc"));
  const nlohmann::json summary = nlohmann::json::parse(test::ReadFile(out + "/summary.json"));
  const std::vector<std::string> outputs = summary["outputs"];
  EXPECT_NE(std::find(outputs.begin(), outputs.end(), "track_0.trc"), outputs.end());
  // CSV (long, world, metres): frame,time_s,track,joint,x_m,y_m,z_m,...; TRC rows from line 7, frame f at 6 + f.
  const auto csv = test::ReadCsvRows(out + "/trajectories.csv");
  std::vector<std::string> trc;
  {
    std::istringstream in(test::ReadFile(out + "/track_0.trc"));
    for (std::string line; std::getline(in, line);) trc.push_back(line);
  }
  ASSERT_GT(trc.size(), 6u + 100u);
  int compared = 0;
  for (size_t i = 1; i < csv.size(); i += 97) {  // a spread of frames and joints
    const int frame = std::stoi(csv[i][0]);
    const std::optional<int> joint = JointFromName(csv[i][3]);
    ASSERT_TRUE(joint) << csv[i][3];
    std::vector<std::string> cells;
    std::istringstream row(trc.at(6 + frame));
    for (std::string cell; std::getline(row, cell, '\t');) cells.push_back(cell);
    ASSERT_GT(cells.size(), static_cast<size_t>(4 + 3 * *joint)) << trc.at(6 + frame);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(std::stod(cells[2 + 3 * *joint + k]), 1000 * std::stod(csv[i][4 + k]), 0.6) << frame << " " << *joint;
    ++compared;
  }
  EXPECT_GT(compared, 20);
  // Only the TRC; and a wrong list.
  r = test::RunPlcr("video -q --no-video --export trc -k " + Sample("openpose") + " --out " + (dir / "t"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "t/track_0.trc"));
  EXPECT_FALSE(fs::exists(dir / "t/track_0.bvh"));
  r = test::RunPlcr("video -q --no-video --export bvh,obj -k " + Sample("openpose") + " --out " + (dir / "u"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--export"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bvh,obj"), std::string::npos) << r.output;
}

// --export bvh,trc,glb: the three files per track; the glb's waist (its
// root's translation, m) is the CSV's waist at every frame.
TEST(Outputs, ExportGlbWritesABinaryGltfBesideTheBvhAndTrc) {
  test::TempDir dir;
  const std::string out = dir / "v";
  auto r = test::RunPlcr("video -q --no-video --export bvh,trc,glb -k " + Sample("openpose") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(" track_0.bvh track_0.trc track_0.glb"), std::string::npos) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(test::ReadFile(out + "/summary.json"));
  const std::vector<std::string> outputs = summary["outputs"];
  for (const char* name : {"track_0.bvh", "track_0.trc", "track_0.glb"}) {
    EXPECT_TRUE(fs::exists(out + "/" + name)) << name;
    EXPECT_NE(std::find(outputs.begin(), outputs.end(), name), outputs.end()) << name;
  }
  const std::string glb = test::ReadFile(out + "/track_0.glb");
  ASSERT_GT(glb.size(), 28u);
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    std::memcpy(&v, glb.data() + at, 4);
    return v;
  };
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_EQ(u32(8), glb.size());
  const nlohmann::json gltf = nlohmann::json::parse(glb.substr(20, u32(12)));
  const std::string bin = glb.substr(20 + u32(12) + 8);
  const nlohmann::json& animation = gltf["animations"][0];
  EXPECT_EQ(animation["name"], "track_0");
  ASSERT_EQ(animation["channels"][0]["target"]["path"], "translation");
  const nlohmann::json& accessor = gltf["accessors"][animation["samplers"][0]["output"].get<int>()];
  const size_t offset = gltf["bufferViews"][accessor["bufferView"].get<int>()]["byteOffset"].get<size_t>();
  const auto csv = test::ReadCsvRows(out + "/trajectories.csv");
  int compared = 0;
  for (size_t i = 1; i < csv.size(); ++i) {
    if (csv[i][3] != "waist") continue;
    const size_t frame = std::stoul(csv[i][0]);
    ASSERT_LT(frame, accessor["count"].get<size_t>());
    float waist[3];
    std::memcpy(waist, bin.data() + offset + 12 * frame, 12);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(waist[k], std::stod(csv[i][4 + k]), 1e-4) << frame;
    ++compared;
  }
  EXPECT_EQ(compared, 150);
}

}  // namespace
}  // namespace plcr
