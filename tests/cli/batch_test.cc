// plcr batch through the executable: manifest errors name file, line and field;
// every clip gets its folder; a complete clip is skipped, a changed one redone;
// a failed clip is tried twice and listed; a batch stopped by SIGTERM mid-clip
// is finished by the next run without redoing the finished clips; --task-index
// and --chunk pick the clips of a Slurm task; --merge gives the batch summary;
// the generated sbatch script runs a task.
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdarg>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace plcr {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

nlohmann::json Json(const std::string& path) { return nlohmann::json::parse(Read(path)); }

std::string Q(const std::string& s) { return "'" + s + "'"; }

// The rows of batch_summary.json, without the timings.
nlohmann::json Rows(const std::string& out) {
  nlohmann::json rows = Json(out + "/batch_summary.json")["clips"];
  for (auto& r : rows) r.erase("seconds");
  return rows;
}

std::string StatusOf(const std::string& out, const std::string& clip) {
  const nlohmann::json summary = Json(out + "/batch_summary.json");
  for (const auto& r : summary["clips"])
    if (r["name"] == clip) return r["status"];
  return "(absent)";
}

fs::file_time_type Mtime(const std::string& path) { return fs::last_write_time(path); }

// Clips made once for the whole suite: three 10-frame synthetic clips with a
// video (plcr synth), and a long keypoint CSV (600 frames) for the stop test.
class Batch : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    for (int i = 0; i < 3; ++i) {
      const auto r = test::RunPlcr(Format("synth --bvh %s --out %s --frames 10 --start %d --seed %d",
                                          Q(test::TestData("cmu_02_01_head.bvh")).c_str(),
                                          Q(*dir_ / ("c" + std::to_string(i))).c_str(), i * 4, i + 1));
      ASSERT_EQ(r.exit_code, 0) << r.output;
    }
    Write(*dir_ / "long.csv", test::LoopedSampleKeypointCsv(600));  // the sample's 2D truth, looped
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2))) {
    char buffer[4096];
    va_list args;
    va_start(args, format);
    std::vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    return buffer;
  }
  // clips.csv in the suite's folder (paths relative to it).
  std::string Manifest(const std::string& name, const std::string& text) {
    Write(*dir_ / name, text);
    return *dir_ / name;
  }
  std::string ThreeClips() {
    return Manifest("three.csv",
                    "keypoints,video,out\n"
                    "c0/openpose,c0/video.mp4,clip0\n"
                    "# a comment\n"
                    "c1/openpose,,clip1\n"
                    "\"c2/openpose\",c2/video.mp4,clip2\n");
  }
  test::TempDir out_;
  static test::TempDir* dir_;
};
test::TempDir* Batch::dir_ = nullptr;

TEST_F(Batch, ManifestErrorsNameFileLineAndField) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"video,out\nc0/video.mp4,a\n", "bad.csv:1: the header has no 'keypoints' column"},
      {"keypoints,out\nc0/openpose,a\nc1/openpose\n", "bad.csv:3: 1 fields, the header has 2"},
      {"keypoints,out\nc0/openpose,a\nmissing/x.csv,b\n", "bad.csv:3: field 'keypoints':"},
      {"keypoints,video\nc0/openpose,c0/none.mp4\n", "bad.csv:2: field 'video':"},
      {"keypoints,out\nc0/openpose,a\nc1/openpose,a\n", "bad.csv:3: field 'out': 'a' is also the folder of line 2"},
      {"keypoints,out\nc0/openpose,../up\n", "bad.csv:2: field 'out': '../up' is not a folder name"},
      {"keypoints,out,fps\nc0/openpose,a,30\nc1/openpose,b,fast\n", "bad.csv:3: field 'fps':"},
      {"keypoints,frobnicate\nc0/openpose,1\n", "bad.csv:2: field 'frobnicate':"},
      {"keypoints,threads\nc0/openpose,1\n", "bad.csv:1: column 'threads': set by plcr batch"},
      {"keypoints,out\n\"c0/openpose,a\n", "bad.csv:2: expected a closing '\"' for the quoted field"},
  };
  for (const Case& c : cases) {
    const std::string manifest = Manifest("bad.csv", c.text);
    const auto r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out_ / "o"));
    EXPECT_EQ(r.exit_code, 2) << c.text << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << r.output;
    EXPECT_FALSE(fs::exists(out_ / "o/a")) << "a clip ran despite the bad manifest";
  }
  const auto r = test::RunPlcr("batch --manifest " + Q(ThreeClips()) + " --out " + Q(out_ / "o") + " -- --fps x");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("--: the plcr video options given to every clip"), std::string::npos) << r.output;
}

TEST_F(Batch, ResumeSkipsCompleteClipsAndRedoesChangedOnes) {
  const std::string out = out_ / "runs";
  const std::string manifest = ThreeClips();
  auto r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " --jobs 2 -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* clip : {"clip0", "clip1", "clip2"}) {
    EXPECT_EQ(StatusOf(out, clip), "complete") << r.output;
    for (const char* f : {"trajectories.csv", "track_0.bvh", "summary.json", "log.txt", "batch.json"})
      EXPECT_TRUE(fs::exists(out + "/" + clip + "/" + f)) << clip << "/" << f;
    const nlohmann::json s = Json(out + "/" + clip + "/summary.json");
    EXPECT_EQ(s["fingerprint"]["inputs"][0]["role"], "keypoints");
    EXPECT_GT(s["fingerprint"]["inputs"][0]["size"].get<int64_t>(), 0);
    EXPECT_EQ(s["fingerprint"]["options"].get<std::string>().size(), 16u);
  }
  EXPECT_NE(r.output.find("batch: [3/3]"), std::string::npos) << r.output;  // a line per clip, no terminal needed
  const std::string csv = Read(out + "/batch_summary.csv");
  EXPECT_EQ(csv.rfind("name,status,frames,tracks,error,seconds\n", 0), 0u) << csv;
  EXPECT_NE(csv.find("\nclip1,complete,9,1,,"), std::string::npos) << csv;
  EXPECT_EQ(Json(out + "/batch_summary.json")["totals"]["complete"], 3);

  // Again: nothing to do.
  const auto before = Mtime(out + "/clip0/trajectories.csv");
  r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* clip : {"clip0", "clip1", "clip2"}) EXPECT_EQ(StatusOf(out, clip), "skipped") << r.output;
  EXPECT_EQ(Mtime(out + "/clip0/trajectories.csv"), before);

  // One clip's input changes (a keypoint file rewritten): only it is redone.
  const std::string first = (fs::directory_iterator(*dir_ / "c1/openpose"))->path().string();
  Write(first, Read(first) + " ");
  r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(StatusOf(out, "clip0"), "skipped");
  EXPECT_EQ(StatusOf(out, "clip1"), "complete");
  EXPECT_EQ(StatusOf(out, "clip2"), "skipped");
  EXPECT_EQ(Mtime(out + "/clip0/trajectories.csv"), before);

  // Other options: every clip is redone.
  r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " -- --no-video --smooth false");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* clip : {"clip0", "clip1", "clip2"}) EXPECT_EQ(StatusOf(out, clip), "complete") << r.output;

  // A whole batch locks its folder.
  {
    const int fd = ::open((out + "/.plcr.lock").c_str(), O_RDWR);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " -- --no-video");
    EXPECT_EQ(r.exit_code, 4) << r.output;
    EXPECT_NE(r.output.find("in use by another plcr run"), std::string::npos) << r.output;
    ::close(fd);
  }
  // A clip's folder in use by another run (an array submitted twice): failed, its files left alone.
  {
    const std::string log_before = Read(out + "/clip0/log.txt");
    const int fd = ::open((out + "/clip0/.plcr.lock").c_str(), O_RDWR);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " --task-index 0 -- --no-video");
    EXPECT_EQ(r.exit_code, 6) << r.output;
    EXPECT_NE(r.output.find("clip0: failed"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("in use by another plcr run"), std::string::npos) << r.output;
    EXPECT_EQ(Read(out + "/clip0/log.txt"), log_before);
    EXPECT_TRUE(fs::exists(out + "/clip0/batch.json"));
    ::close(fd);
  }
}

TEST_F(Batch, AFailedClipIsTriedTwiceAndListed) {
  const std::string out = out_ / "runs";
  // A keypoint file that is there but not one: plcr video fails on it, with its own words.
  Write(*dir_ / "broken.csv", "frame,track,joint\n");
  const std::string manifest = Manifest("fail.csv", "keypoints,out\nbroken.csv,bad\nc1/openpose,good\n");
  const auto r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " -- --no-video");
  EXPECT_EQ(r.exit_code, 6) << r.output;
  EXPECT_NE(r.output.find("failed: bad: exit code 2: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("broken.csv"), std::string::npos) << r.output;
  const nlohmann::json s = Json(out + "/batch_summary.json");
  EXPECT_EQ(s["clips"][0]["status"], "failed");
  EXPECT_EQ(s["clips"][0]["attempts"], 2);
  EXPECT_EQ(s["clips"][1]["status"], "complete");
  EXPECT_EQ(s["totals"]["failed"], 1);
  EXPECT_NE(Read(out + "/bad/log.txt").find("attempt 2"), std::string::npos);
}

TEST_F(Batch, AStoppedBatchIsFinishedByTheNextRunWithoutRedoingFinishedClips) {
  const std::string out = out_ / "runs";
  const std::string manifest =
      Manifest("stop.csv", "keypoints,out\nc0/openpose,first\nlong.csv,long\nc2/openpose,last\n");
  const std::string log = out_ / "batch.log";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(PLCR_BINARY, PLCR_BINARY, "batch", "--manifest", manifest.c_str(), "--out", out.c_str(), "--jobs", "1",
            "--threads-per-clip", "1", "--", "--no-video", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until the first clip is done and the long one is writing its outputs (its temporary
  // trajectories.csv.tmp-<pid>: past start-up, so it stops cleanly), then stop the batch.
  auto long_is_writing = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out + "/long", ec))
      if (e.path().filename().string().rfind("trajectories.csv.tmp-", 0) == 0) return true;
    return false;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!(fs::exists(out + "/first/batch.json") && long_is_writing()) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(long_is_writing()) << Read(log);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << Read(log);
  EXPECT_EQ(WEXITSTATUS(status), 5) << Read(log);
  EXPECT_EQ(StatusOf(out, "first"), "complete") << Read(log);
  EXPECT_EQ(StatusOf(out, "long"), "interrupted") << Read(log);
  EXPECT_EQ(StatusOf(out, "last"), "interrupted") << Read(log);
  ASSERT_TRUE(fs::exists(out + "/long/summary.json")) << Read(log);
  EXPECT_EQ(Json(out + "/long/summary.json")["status"], "interrupted");  // the clip itself stopped cleanly
  const int partial = Json(out + "/long/summary.json")["timing"]["frames"];
  EXPECT_LT(partial, 600);
  const auto first_made = Mtime(out + "/first/trajectories.csv");

  const auto r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(StatusOf(out, "first"), "skipped");
  EXPECT_EQ(StatusOf(out, "long"), "complete");
  EXPECT_EQ(StatusOf(out, "last"), "complete");
  EXPECT_EQ(Json(out + "/long/summary.json")["timing"]["frames"], 600);
  EXPECT_EQ(Mtime(out + "/first/trajectories.csv"), first_made);
}

TEST_F(Batch, TaskIndexAndChunkPickTheClipsAndMergeEqualsTheLocalBatch) {
  std::string text = "keypoints,out\n";
  for (int i = 0; i < 5; ++i) text += "c" + std::to_string(i % 3) + "/openpose,k" + std::to_string(i) + "\n";
  const std::string manifest = Manifest("five.csv", text);
  const std::string tasks = out_ / "tasks";
  auto run_task = [&](const std::string& how) {
    return test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(tasks) + " --chunk 2 " + how +
                         " -- --no-video");
  };
  auto r = run_task("--task-index 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(tasks + "/k0"));
  EXPECT_FALSE(fs::exists(tasks + "/k1"));
  EXPECT_TRUE(fs::exists(tasks + "/k2/trajectories.csv"));
  EXPECT_TRUE(fs::exists(tasks + "/k3/trajectories.csv"));
  EXPECT_FALSE(fs::exists(tasks + "/k4"));
  EXPECT_FALSE(fs::exists(tasks + "/batch_summary.json"));  // a task leaves the summary to --merge
  // The merge of an unfinished array lists the clips not run.
  r = test::RunPlcr("batch --merge " + Q(tasks));
  EXPECT_EQ(r.exit_code, 6) << r.output;
  EXPECT_EQ(StatusOf(tasks, "k0"), "pending");
  EXPECT_EQ(StatusOf(tasks, "k2"), "complete");
  // The task index from Slurm's environment.
  ::setenv("SLURM_ARRAY_TASK_ID", "2", 1);
  r = run_task("");
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("batch: 1 clip:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("k4: complete"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tasks + "/k0"));
  r = run_task("--task-index 3");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("--task-index: 3 is past the last task, 2"), std::string::npos) << r.output;

  // Fresh: tasks 0..2 one by one, merged, equal the local batch of the same clips.
  const std::string array = out_ / "array", local = out_ / "local";
  for (const char* i : {"2", "0", "1"}) {
    r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(array) + " --chunk 2 --task-index " + i +
                      " -- --no-video");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  r = test::RunPlcr("batch --merge " + Q(array));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(local) + " --jobs 2 -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Rows(array), Rows(local));
  EXPECT_EQ(Rows(array).size(), 5u);
  for (int i = 0; i < 5; ++i) {
    const std::string k = "/k" + std::to_string(i) + "/trajectories.csv";
    EXPECT_EQ(Read(array + k), Read(local + k)) << k;
  }
}

TEST_F(Batch, TheSlurmScriptIsAnArrayOfTasksThatRun) {
  const std::string manifest = ThreeClips();
  const std::string out = out_ / "cluster", script = out_ / "job.sh";
  auto r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " --slurm-script " + Q(script) +
                         " --array-limit 2 --cpus-per-task 1 --mem 1G --time 00:10:00 -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string s = Read(script);
  for (const char* part :
       {"#!/bin/bash\n", "#SBATCH --array=0-2%2\n", "#SBATCH --cpus-per-task=1\n", "#SBATCH --mem=1G\n",
        "#SBATCH --time=00:10:00\n", "--task-index \"$SLURM_ARRAY_TASK_ID\"", " -- --no-video\n"})
    EXPECT_NE(s.find(part), std::string::npos) << "missing '" << part << "' in:\n" << s;
  EXPECT_TRUE(fs::is_directory(out + "/slurm"));
  EXPECT_TRUE(fs::exists(out + "/batch_plan.json"));
  EXPECT_FALSE(fs::exists(out + "/clip0")) << "writing the script ran a clip";
  // What one array task does, without Slurm.
  const int code = std::system(("SLURM_ARRAY_TASK_ID=1 bash " + Q(script) + " >/dev/null 2>&1").c_str());
  ASSERT_TRUE(WIFEXITED(code));
  EXPECT_EQ(WEXITSTATUS(code), 0);
  EXPECT_FALSE(fs::exists(out + "/clip0"));
  EXPECT_EQ(Json(out + "/clip1/summary.json")["status"], "complete");
  r = test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " --slurm-script " + Q(script) +
                    " --mem 'a b'");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("--mem"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace plcr
