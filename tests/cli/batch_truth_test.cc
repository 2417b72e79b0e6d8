// plcr batch tells the truth (issue 23's classes, each through the executable):
// a resume redoes a clip whose outputs went or changed, whose inputs changed
// while it was read, whose record is malformed; --merge applies the same test;
// manifests are checked whole before anything runs (values, clashes, names,
// a BOM, folders that hold each other); a clip killed from outside is retried;
// the Slurm script never overwrites another file and quotes odd folders; and a
// batch killed at random moments, resumed, ends with the outputs of a clean run.
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

namespace plcr {
namespace {

namespace fs = std::filesystem;
using test::ReadFile;

void Write(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

nlohmann::json Json(const std::string& path) { return nlohmann::json::parse(ReadFile(path)); }

std::string Q(const std::string& s) { return "'" + s + "'"; }

nlohmann::json Row(const std::string& out, const std::string& clip) {
  const nlohmann::json summary = Json(out + "/batch_summary.json");
  for (const auto& r : summary["clips"])
    if (r["name"] == clip) return r;
  return nlohmann::json();
}
std::string StatusOf(const std::string& out, const std::string& clip) {
  const nlohmann::json r = Row(out, clip);
  return r.is_null() ? "(absent)" : r["status"].get<std::string>();
}

pid_t Spawn(const std::vector<std::string>& args, const std::string& log) { return test::SpawnPlcr(args, log, true); }

int WaitFor(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// True once dir holds the temporary of trajectories.csv (the run is past reading its inputs).
bool Writing(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind("trajectories.csv.tmp-", 0) == 0) return true;
  return false;
}

template <typename Predicate>
bool WaitUntil(Predicate done, int seconds = 60) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// The pid in a clip folder's lock file (its plcr video while it runs).
pid_t LockHolder(const std::string& dir) {
  std::istringstream in(ReadFile(dir + "/.plcr.lock"));
  long pid = 0;
  in >> pid;
  return static_cast<pid_t>(pid);
}

class BatchTruth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    for (int i = 0; i < 3; ++i) {
      const auto r = test::RunPlcr("synth --bvh " + Q(test::TestData("cmu_02_01_head.bvh")) + " --out " +
                                   Q(*dir_ / ("c" + std::to_string(i))) + " --frames 10 --start " +
                                   std::to_string(i * 4) + " --seed " + std::to_string(i + 1));
      ASSERT_EQ(r.exit_code, 0) << r.output;
    }
    Write(*dir_ / "long.csv", test::LoopedSampleKeypointCsv(400));  // the sample's 2D truth, looped
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string In(const std::string& name) { return *dir_ / name; }
  static std::string Manifest(const std::string& name, const std::string& text) {
    Write(In(name), text);
    return In(name);
  }
  static std::string ThreeClips() {
    return Manifest("three.csv", "keypoints,out\nc0/openpose,a\nc1/openpose,b\nc2/openpose,c\n");
  }
  static test::CommandResult Batch(const std::string& manifest, const std::string& out, const std::string& rest = "") {
    return test::RunPlcr("batch --manifest " + Q(manifest) + " --out " + Q(out) + " " + rest);
  }
  test::TempDir out_;
  static test::TempDir* dir_;
};
test::TempDir* BatchTruth::dir_ = nullptr;

TEST_F(BatchTruth, AResumeRedoesAClipWhoseOutputsAreGoneOrChanged) {
  const std::string out = out_ / "runs", manifest = ThreeClips();
  auto r = Batch(manifest, out, "-- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json record = Json(out + "/a/batch.json");
  ASSERT_TRUE(record["outputs"].is_array()) << record.dump();
  std::set<std::string> listed;
  for (const auto& o : record["outputs"]) listed.insert(o["name"].get<std::string>());
  EXPECT_EQ(listed, (std::set<std::string>{"trajectories.csv", "track_0.bvh", "summary.json"})) << record.dump();

  fs::remove(out + "/a/trajectories.csv");                                 // gone
  Write(out + "/b/track_0.bvh", ReadFile(out + "/b/track_0.bvh") + "\n");  // changed
  r = test::RunPlcr("batch --merge " + Q(out));
  EXPECT_EQ(r.exit_code, 6) << r.output;
  EXPECT_EQ(StatusOf(out, "a"), "pending");
  EXPECT_NE(Row(out, "a")["error"].get<std::string>().find("trajectories.csv is gone"), std::string::npos)
      << Row(out, "a").dump();
  EXPECT_EQ(StatusOf(out, "b"), "pending");
  EXPECT_NE(Row(out, "b")["error"].get<std::string>().find("track_0.bvh changed"), std::string::npos)
      << Row(out, "b").dump();
  EXPECT_EQ(StatusOf(out, "c"), "complete");

  r = Batch(manifest, out, "-- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(StatusOf(out, "a"), "complete");
  EXPECT_EQ(StatusOf(out, "b"), "complete");
  EXPECT_EQ(StatusOf(out, "c"), "skipped");
  EXPECT_TRUE(fs::exists(out + "/a/trajectories.csv"));
  EXPECT_EQ(test::RunPlcr("batch --merge " + Q(out)).exit_code, 0);
}

TEST_F(BatchTruth, TheFingerprintIsOfTheInputsAsTheyWereRead) {
  fs::copy_file(In("long.csv"), In("growing.csv"), fs::copy_options::overwrite_existing);
  const std::string out = out_ / "runs";
  const std::string manifest = Manifest("growing_clips.csv", "keypoints,out\ngrowing.csv,g\n");
  const std::string log = out_ / "log.txt";
  const uintmax_t size_read = fs::file_size(In("growing.csv"));
  const pid_t pid =
      Spawn({"batch", "--manifest", manifest, "--out", out, "--threads-per-clip", "1", "--", "--no-video"}, log);
  ASSERT_TRUE(WaitUntil([&] { return Writing(out + "/g"); })) << ReadFile(log);
  // The keypoints grow while the clip runs (it has read them).
  Write(In("growing.csv"), ReadFile(In("growing.csv")) + "400,0,waist,1,1,1\n");
  ASSERT_EQ(WaitFor(pid), 0) << ReadFile(log);
  const nlohmann::json summary = Json(out + "/g/summary.json");
  EXPECT_EQ(summary["fingerprint"]["inputs"][0]["size"].get<uintmax_t>(), size_read);
  EXPECT_NE(summary.dump().find("changed while this run read it"), std::string::npos) << summary["warnings"];
  const auto r = Batch(manifest, out, "-- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(StatusOf(out, "g"), "complete") << "the grown keypoints were not redone: " << r.output;
}

TEST_F(BatchTruth, MergeAppliesTheResumeTest) {
  const std::string out = out_ / "runs", manifest = ThreeClips();
  ASSERT_EQ(Batch(manifest, out, "-- --no-video").exit_code, 0);
  // Later: a Slurm script with other options (a new plan), and a touched input.
  auto r = Batch(manifest, out, "--slurm-script " + Q(out_ / "job.sh") + " -- --no-video --cold");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::RunPlcr("batch --merge " + Q(out));
  EXPECT_EQ(r.exit_code, 6) << r.output;
  for (const char* clip : {"a", "b", "c"}) {
    EXPECT_EQ(StatusOf(out, clip), "pending") << r.output;
    EXPECT_NE(
        Row(out, clip)["error"].get<std::string>().find("run with the options '--no-video', now '--no-video --cold'"),
        std::string::npos)
        << Row(out, clip).dump();
  }
  ASSERT_EQ(Batch(manifest, out, "-- --no-video").exit_code, 0);  // the plan of these options again
  ASSERT_EQ(test::RunPlcr("batch --merge " + Q(out)).exit_code, 0);
  const fs::path first = *fs::directory_iterator(In("c1/openpose"));
  fs::last_write_time(first, fs::last_write_time(first) + std::chrono::seconds(5));
  r = test::RunPlcr("batch --merge " + Q(out));
  EXPECT_EQ(r.exit_code, 6) << r.output;
  EXPECT_EQ(StatusOf(out, "a"), "complete");
  EXPECT_EQ(StatusOf(out, "b"), "pending");
  EXPECT_NE(Row(out, "b")["error"].get<std::string>().find("the keypoints " + In("c1/openpose") + " changed"),
            std::string::npos)
      << Row(out, "b").dump();
}

TEST_F(BatchTruth, AMalformedRecordOrSummaryIsRedoneAndNamed) {
  const std::string out = out_ / "runs", manifest = ThreeClips();
  ASSERT_EQ(Batch(manifest, out, "-- --no-video").exit_code, 0);
  nlohmann::json record = Json(out + "/a/batch.json");
  record["status"] = 5;
  Write(out + "/a/batch.json", record.dump());
  nlohmann::json summary = Json(out + "/b/summary.json");
  summary["timing"]["frames"] = "many";
  Write(out + "/b/summary.json", summary.dump());
  auto r = test::RunPlcr("batch --merge " + Q(out));
  EXPECT_EQ(r.exit_code, 6) << r.output;
  EXPECT_EQ(r.output.find("json.exception"), std::string::npos) << r.output;
  EXPECT_EQ(StatusOf(out, "a"), "failed");
  EXPECT_NE(Row(out, "a")["error"].get<std::string>().find(
                out + "/a/batch.json: field 'status': expected a string, got number"),
            std::string::npos)
      << Row(out, "a").dump();
  EXPECT_EQ(StatusOf(out, "b"), "pending");
  EXPECT_NE(Row(out, "b")["error"].get<std::string>().find("field 'timing.frames': expected a whole number"),
            std::string::npos)
      << Row(out, "b").dump();
  r = Batch(manifest, out, "-- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(StatusOf(out, "a"), "complete");
  EXPECT_EQ(StatusOf(out, "b"), "complete");
  EXPECT_EQ(StatusOf(out, "c"), "skipped");
  // The plan is the batch's own: a malformed one is an error naming it, not a library exception.
  Write(out + "/batch_plan.json", R"({"clips": [{"name": 3}]})");
  r = test::RunPlcr("batch --merge " + Q(out));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("batch_plan.json: field 'clips[0].name': expected a string, got number"), std::string::npos)
      << r.output;
}

TEST_F(BatchTruth, TheManifestIsCheckedWholeBeforeAnyClipRuns) {
  Write(In("bom.csv"), "\xEF\xBB\xBFkeypoints,out\nc0/openpose,bom\n");
  struct Case {
    const char* text;
    const char* after_dashes;
    int code;
    const char* expected;
  };
  const Case cases[] = {
      {"keypoints,out,canvas\nc0/openpose,a,abc\n", "", 2, "m.csv:2: field 'canvas': "},
      {"keypoints,out,csv_layout\nc0/openpose,a,tall\n", "", 2, "m.csv:2: field 'csv_layout': "},
      {"keypoints,out,fps\nc0/openpose,a,0.00001\n", "", 2, "m.csv:2: field 'fps': "},
      {"keypoints,out\nc0/openpose,a\n", "--frame sideways", 3, "the plcr video options given to every clip"},
      {"keypoints,out,fps\nc0/openpose,a,30\n", "--fps 25", 2,
       "m.csv:2: field 'fps': --fps is also given to every clip after -- ('--fps')"},
      {"keypoints,out,help\nc0/openpose,a,x\n", "", 2, "m.csv:1: column 'help': not a plcr video option"},
      {"keypoints,out\nc0/openpose,batch_summary.json\n", "", 2,
       "m.csv:2: field 'out': 'batch_summary.json' is a file"},
      {"keypoints,out\nc0/openpose,slurm\n", "", 2, "field 'out': 'slurm' is a file of the batch's own"},
      {"keypoints,out,follow,format\nc0/openpose,a,true,coco\n", "--canvas 64x48", 2,
       "m.csv:2: the clip's plcr video options (--follow=true --format=coco --no-video --canvas 64x48): video: "
       "--format "
       "coco: a keypoint stream"},
  };
  for (const Case& c : cases) {
    const std::string out = out_ / "o";
    const auto r = Batch(Manifest("m.csv", c.text), out, std::string("-- --no-video ") + c.after_dashes);
    EXPECT_EQ(r.exit_code, c.code) << c.text << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << r.output;
    EXPECT_FALSE(fs::exists(out + "/a")) << "a clip ran: " << c.text;
    const auto slurm =
        Batch(In("m.csv"), out, "--slurm-script " + Q(out_ / "job.sh") + " -- --no-video " + c.after_dashes);
    EXPECT_EQ(slurm.exit_code, c.code) << slurm.output;
    EXPECT_FALSE(fs::exists(out_ / "job.sh")) << "a script of a bad manifest was written: " << c.text;
  }
  // A byte order mark (Excel's "CSV UTF-8") is skipped.
  const auto r = Batch(In("bom.csv"), out_ / "bom", "-- --no-video");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(StatusOf(out_ / "bom", "bom"), "complete");
}

TEST_F(BatchTruth, AClipFolderThatHoldsOrIsItsInputsIsRefused) {
  const std::string base = out_ / "here";
  fs::create_directories(base);
  fs::copy(In("c0/openpose"), base + "/kpf");
  const std::string manifest = base + "/m.csv";
  Write(manifest, "keypoints,out\nkpf,kpf\n");
  auto r = Batch(manifest, base, "-- --no-video");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(
      r.output.find("the folder of clip 'kpf' (" + base + "/kpf) is inside its keypoints folder " + base + "/kpf"),
      std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(base + "/kpf/summary.json"));
  // The keypoints folder inside the clip's folder.
  fs::create_directories(base + "/clip");
  fs::rename(base + "/kpf", base + "/clip/kpf");
  Write(manifest, "keypoints,out\nclip/kpf,clip\n");
  r = Batch(manifest, base, "-- --no-video");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("is inside the clip's folder"), std::string::npos) << r.output;
  // --out a regular file: said so.
  Write(out_ / "afile", "x");
  r = Batch(ThreeClips(), out_ / "afile", "-- --no-video");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find(std::string(out_ / "afile") + ": exists and is not a folder"), std::string::npos) << r.output;
}

TEST_F(BatchTruth, AFailedRunDoesNotKeepThePreviousSummaryAndReportsItsOwnError) {
  const std::string out = out_ / "runs";
  Write(In("changing.csv"), ReadFile(In("long.csv")));
  const std::string manifest = Manifest("changing_clips.csv", "keypoints,out\nchanging.csv,x\n");
  ASSERT_EQ(Batch(manifest, out, "-- --no-video").exit_code, 0);
  Write(In("changing.csv"), "frame,track,joint,x,y,confidence\n0,0,waist,1,oops,1\n");
  const auto r = Batch(manifest, out, "--retries 0 -- --no-video");
  EXPECT_EQ(r.exit_code, 6) << r.output;
  EXPECT_EQ(StatusOf(out, "x"), "failed");
  EXPECT_EQ(Row(out, "x")["frames"], 0) << "the row reports the previous run's figures";
  EXPECT_NE(Row(out, "x")["error"].get<std::string>().find("changing.csv:2: column 'y'"), std::string::npos)
      << Row(out, "x").dump();
  EXPECT_FALSE(fs::exists(out + "/x/summary.json") && Json(out + "/x/summary.json")["status"] == "complete");
}

TEST_F(BatchTruth, AClipKilledFromOutsideIsFailedAndRetried) {
  const std::string out = out_ / "runs", log = out_ / "log.txt";
  const std::string manifest = Manifest("kill.csv", "keypoints,out\nlong.csv,long\n");
  for (int retries : {1, 0}) {
    fs::remove_all(out);
    const pid_t pid = Spawn({"batch", "--manifest", manifest, "--out", out, "--retries", std::to_string(retries),
                             "--threads-per-clip", "1", "--", "--no-video"},
                            log);
    ASSERT_TRUE(WaitUntil([&] { return Writing(out + "/long"); })) << ReadFile(log);
    const pid_t clip = LockHolder(out + "/long");
    ASSERT_GT(clip, 0);
    ASSERT_NE(clip, pid);
    ::kill(clip, retries == 1 ? SIGKILL : SIGTERM);
    const int code = WaitFor(pid);
    const nlohmann::json row = Row(out, "long");
    if (retries == 1) {
      EXPECT_EQ(code, 0) << ReadFile(log);
      EXPECT_EQ(row["status"], "complete") << row.dump();
      EXPECT_EQ(row["attempts"], 2) << row.dump();
      EXPECT_NE(ReadFile(out + "/long/log.txt").find("attempt 2"), std::string::npos);
    } else {
      EXPECT_EQ(code, 6) << ReadFile(log);
      EXPECT_EQ(row["status"], "failed") << row.dump();
      EXPECT_NE(row["error"].get<std::string>().find("from outside the batch"), std::string::npos) << row.dump();
      EXPECT_NE(ReadFile(log).find("1 failed"), std::string::npos) << ReadFile(log);
    }
  }
}

TEST_F(BatchTruth, TaskIndexFromSlurmOutOfRangeIsRefused) {
  for (const char* id : {"4294967296", "99999999999999999999", "-1", "1x"}) {
    const auto r = test::RunShell("SLURM_ARRAY_TASK_ID=" + std::string(id) + " " + PLCR_BINARY + " batch --manifest " +
                                  Q(ThreeClips()) + " --out " + Q(out_ / "o") + " -- --no-video");
    EXPECT_EQ(r.exit_code, 3) << id << r.output;
    EXPECT_NE(r.output.find("SLURM_ARRAY_TASK_ID: not a task index"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out_ / "o/a"));
  }
}

TEST_F(BatchTruth, TheSlurmScriptOverwritesOnlyItsOwnAndQuotesTheFolder) {
  const std::string manifest = ThreeClips();
  const std::string manifest_text = ReadFile(manifest);
  const std::string out = out_ / "runs 100%x";
  // Not over the manifest, another file or the plan.
  Write(out_ / "notes.txt", "mine\n");
  for (const std::string& target : {manifest, std::string(out_ / "notes.txt")}) {
    const auto r = Batch(manifest, out, "--slurm-script " + Q(target) + " -- --no-video");
    EXPECT_EQ(r.exit_code, 4) << r.output;
    EXPECT_NE(r.output.find(target + ": exists and is not a script plcr batch"), std::string::npos) << r.output;
  }
  EXPECT_EQ(ReadFile(manifest), manifest_text);
  EXPECT_EQ(ReadFile(out_ / "notes.txt"), "mine\n");
  auto r = Batch(manifest, out, "--slurm-script " + Q(out_ / "job.sh") + " -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = Batch(manifest, out, "--slurm-script " + Q(out + "/batch_plan.json") + " -- --no-video");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_TRUE(nlohmann::json::accept(ReadFile(out + "/batch_plan.json")));
  // Its own script is rewritten.
  r = Batch(manifest, out, "--slurm-script " + Q(out_ / "job.sh") + " --mem 2G -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string script = ReadFile(out_ / "job.sh");
  EXPECT_NE(script.find("#SBATCH --mem=2G\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --output=\"" + std::string(out_ / "runs 100%%x") + "/slurm/\"%A_%a.out\n"),
            std::string::npos)
      << script;
  EXPECT_NE(r.output.find("3 clips, 3 array tasks"), std::string::npos) << r.output;
  // What a task does, without Slurm: its folder with the blank and the '%'.
  const int code = std::system(("SLURM_ARRAY_TASK_ID=0 bash " + Q(out_ / "job.sh") + " >/dev/null 2>&1").c_str());
  ASSERT_TRUE(WIFEXITED(code));
  EXPECT_EQ(WEXITSTATUS(code), 0);
  EXPECT_EQ(Json(out + "/a/summary.json")["status"], "complete");
}

// Kills the batch (SIGKILL of its process group, as a node that dies), stops it
// (SIGTERM, as Slurm's cancel) or kills one clip (SIGKILL) at random moments,
// over rounds; after each, the clips that --merge calls complete keep their
// outputs untouched by the next round, and the last, undisturbed run leaves
// every output equal to a clean run's. PLCR_TEST_SEED repeats a sequence.
TEST_F(BatchTruth, KilledAtRandomMomentsAndResumedEndsAsACleanRun) {
  std::string text = "keypoints,out\nlong.csv,long\n";
  for (int i = 0; i < 5; ++i) text += "c" + std::to_string(i % 3) + "/openpose,k" + std::to_string(i) + "\n";
  const std::string manifest = Manifest("crash.csv", text);
  const std::vector<std::string> names = {"long", "k0", "k1", "k2", "k3", "k4"};
  const std::string clean = out_ / "clean", out = out_ / "crash", log = out_ / "crash.log";
  ASSERT_EQ(Batch(manifest, clean, "--jobs 2 -- --no-video").exit_code, 0);

  const char* seed_text = std::getenv("PLCR_TEST_SEED");
  const unsigned seed = seed_text ? static_cast<unsigned>(std::stoul(seed_text)) : std::random_device{}();
  SCOPED_TRACE("PLCR_TEST_SEED=" + std::to_string(seed));
  std::mt19937 random(seed);
  const std::vector<std::string> run = {"batch", "--manifest",         manifest, "--out", out,         "--jobs",
                                        "2",     "--threads-per-clip", "1",      "--",    "--no-video"};
  for (int round = 0; round < 5; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    // What is complete now, by the resume test, with its outputs' times.
    std::map<std::string, fs::file_time_type> complete;
    if (fs::exists(out + "/batch_plan.json")) {
      test::RunPlcr("batch --merge " + Q(out));
      for (const std::string& n : names)
        if (StatusOf(out, n) == "complete") complete[n] = fs::last_write_time(out + "/" + n + "/trajectories.csv");
    }
    const pid_t pid = Spawn(run, log);
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(50, 1500)(random)));
    const int how = std::uniform_int_distribution<int>(0, 2)(random);
    if (how == 0) {
      ::kill(-pid, SIGKILL);  // the batch and its clips at once
    } else if (how == 1) {
      ::kill(pid, SIGTERM);
    } else {
      for (const std::string& n : names) {
        const std::string lock = out + "/" + n + "/.plcr.lock";
        if (Writing(out + "/" + n) && fs::exists(lock) && LockHolder(out + "/" + n) > 0) {
          ::kill(LockHolder(out + "/" + n), SIGKILL);
          break;
        }
      }
    }
    WaitFor(pid);
    if (how == 0) ::kill(-pid, SIGKILL);  // nothing of the group may outlive the round
    WaitUntil([&] { return ::kill(-pid, 0) != 0; }, 10);
    for (const auto& [n, time] : complete)
      EXPECT_EQ(fs::last_write_time(out + "/" + n + "/trajectories.csv"), time) << n << " was complete and redone";
  }
  const auto r = Batch(manifest, out, "--jobs 2 -- --no-video");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(test::RunPlcr("batch --merge " + Q(out)).exit_code, 0);
  for (const std::string& n : names) {
    EXPECT_EQ(StatusOf(out, n), "complete") << n;
    for (const char* f : {"trajectories.csv", "track_0.bvh"})
      EXPECT_EQ(ReadFile(out + "/" + n + "/" + f), ReadFile(clean + "/" + n + "/" + f)) << n << "/" << f;
    for (const auto& e : fs::directory_iterator(out + "/" + n)) {
      const std::string file = e.path().filename().string();
      EXPECT_EQ(file.find(".tmp-"), std::string::npos) << n << "/" << file << " left behind";
      EXPECT_EQ(file.find(".part"), std::string::npos) << n << "/" << file << " left behind";
    }
  }
}

}  // namespace
}  // namespace plcr
