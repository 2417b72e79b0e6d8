#include "batch/batch.h"

#include "batch/batch_record.h"
#include "pipeline/fingerprint.h"
#include "util/csv.h"
#include "util/error.h"
#include "util/file.h"
#include "util/parallel.h"
#include "util/timer.h"

#include <fmt/format.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

extern char** environ;

namespace plcr {
namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_batch_stop{false};

constexpr const char* kRecordFile = "batch.json";
constexpr const char* kLogFile = "log.txt";
constexpr const char* kPlanFile = "batch_plan.json";

nlohmann::json ClipToJson(const ClipResult& c) {
  return {{"name", c.name},        {"status", ClipStatusName(c.status)},
          {"frames", c.frames},    {"tracks", c.tracks},
          {"error", c.error},      {"seconds", c.seconds},
          {"attempts", c.attempts}};
}

// What the clip's log says went wrong: its last "plcr: error: ..." line, else
// its last line (a parse error of plcr video's options has no prefix).
std::string LastErrorInLog(const fs::path& log) {
  std::ifstream in(log, std::ios::binary);
  std::string line, last_error, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind("plcr: error: ", 0) == 0) last_error = line.substr(13);
    if (line.find_first_not_of(" \t") != std::string::npos && line.rfind("--- plcr batch: attempt", 0) != 0)
      last = line;
  }
  return PrintableText(last_error.empty() ? last : last_error);
}

// summary.json of the clip's folder, or why it cannot be used.
bool ReadVideoSummary(const fs::path& dir, VideoSummaryFile* summary, std::string* why) {
  const std::string path = (dir / "summary.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    *why = "no summary.json";
    return false;
  }
  try {
    *summary = ParseVideoSummaryFile(ReadFileToString(path), path);
    return true;
  } catch (const InputError& e) {
    *why = e.what();
    return false;
  }
}

void WriteSummaryFiles(const std::string& out_dir, const BatchSummary& summary) {
  WriteFileAtomically((fs::path(out_dir) / "batch_summary.json").string(), summary.ToJson().dump(2) + "\n");
  WriteFileAtomically((fs::path(out_dir) / "batch_summary.csv").string(), summary.ToCsv());
}

// One clip being run: its child process and what it has done so far.
struct RunningClip {
  const BatchClip* clip = nullptr;
  size_t slot = 0;  // in the summary
  pid_t pid = -1;
  Timer timer;
  double seconds_before = 0;  // earlier attempts
  int attempts = 0;
  bool signalled = false;  // SIGTERM forwarded
};

class BatchRunner {
 public:
  BatchRunner(const BatchOptions& options, const BatchProgress& progress)
      : options_(options), progress_(progress), executable_(BatchExecutable(options)) {
    const int cores = ResolveThreads(0);
    threads_ = options.threads_per_clip > 0 ? options.threads_per_clip : std::max(1, cores / std::max(1, options.jobs));
  }

  BatchSummary Run(const std::vector<BatchClip>& clips) {
    Timer wall;
    summary_.clips.assign(clips.size(), ClipResult{});
    std::vector<size_t> todo;
    for (size_t i = 0; i < clips.size(); ++i) {
      ClipResult& r = summary_.clips[i];
      r.name = clips[i].name;
      if (WhyNotComplete(clips[i], (fs::path(options_.out_dir) / clips[i].name).string(), &r).empty()) {
        r.status = ClipStatus::kSkipped;
        Finished(r);
      } else {
        todo.push_back(i);
      }
    }
    std::vector<RunningClip> running;
    size_t next = 0;
    while (next < todo.size() || !running.empty()) {
      const bool stop = g_batch_stop.load();
      while (!stop && running.size() < static_cast<size_t>(std::max(1, options_.jobs)) && next < todo.size()) {
        RunningClip c;
        c.clip = &clips[todo[next]];
        c.slot = todo[next];
        ++next;
        if (Start(&c)) running.push_back(c);
      }
      if (stop) {
        summary_.interrupted = true;
        for (RunningClip& c : running)
          if (!c.signalled) {
            ::kill(c.pid, SIGTERM);
            c.signalled = true;
          }
      }
      if (running.empty()) break;
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid == 0 || (pid < 0 && errno == EINTR)) {
        const struct timespec pause = {0, 20 * 1000 * 1000};
        ::nanosleep(&pause, nullptr);
        continue;
      }
      if (pid < 0) break;  // ECHILD: nothing left (should not happen)
      auto it = std::find_if(running.begin(), running.end(), [pid](const RunningClip& c) { return c.pid == pid; });
      if (it == running.end()) continue;
      RunningClip c = *it;
      running.erase(it);
      if (Exited(&c, status)) running.push_back(c);  // retried
    }
    // Clips never started because the batch was stopped.
    for (size_t n = next; n < todo.size(); ++n) {
      ClipResult& r = summary_.clips[todo[n]];
      r.status = ClipStatus::kInterrupted;
      r.error = "not started: the batch was stopped";
    }
    if (g_batch_stop.load()) summary_.interrupted = true;
    summary_.wall_seconds = wall.Seconds();
    return summary_;
  }

 private:
  // Starts an attempt of the clip; false when it could not be (recorded as failed).
  bool Start(RunningClip* c) {
    const BatchClip& clip = *c->clip;
    ClipResult& r = summary_.clips[c->slot];
    const fs::path dir = fs::path(options_.out_dir) / clip.name;
    std::error_code ec;
    fs::create_directories(dir, ec);
    // Another run on this clip (an array submitted twice): leave its folder alone.
    try {
      FolderLock probe(dir.string());
    } catch (const OutputError& e) {
      r.status = ClipStatus::kFailed;
      r.error = e.what();
      r.attempts = c->attempts;
      Finished(r);
      return false;
    }
    // A stale record must not vouch for a new summary, nor a stale summary stand for a run that fails.
    fs::remove(dir / kRecordFile, ec);
    fs::remove(dir / "summary.json", ec);
    const std::string log = (dir / kLogFile).string();
    ++c->attempts;
    {
      std::ofstream out(log, c->attempts == 1 ? std::ios::trunc : std::ios::app);
      if (!out) {
        r.status = ClipStatus::kFailed;
        r.error = "cannot write " + log;
        r.attempts = c->attempts;
        Finished(r);
        return false;
      }
      if (c->attempts > 1) out << "\n--- plcr batch: attempt " << c->attempts << " ---\n";
    }
    std::vector<std::string> args = {executable_, "video", "--keypoints", clip.keypoints};
    if (!clip.video.empty()) args.insert(args.end(), {"--video", clip.video});
    args.insert(args.end(), {"--out", dir.string(), "--threads", std::to_string(threads_)});
    args.insert(args.end(), clip.arguments.begin(), clip.arguments.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    pid_t pid = -1;
    const int error = ::posix_spawn(&pid, executable_.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (error != 0) {
      r.status = ClipStatus::kFailed;
      r.error = fmt::format("cannot start {}: {}", executable_, std::strerror(error));
      r.attempts = c->attempts;
      Finished(r);
      return false;
    }
    c->pid = pid;
    c->timer = Timer();
    return true;
  }

  // The child ended; true when it is started again (a retry).
  bool Exited(RunningClip* c, int status) {
    const BatchClip& clip = *c->clip;
    ClipResult& r = summary_.clips[c->slot];
    const fs::path dir = fs::path(options_.out_dir) / clip.name;
    c->seconds_before += c->timer.Seconds();
    VideoSummaryFile summary;
    std::string summary_problem;
    const bool has_summary = ReadVideoSummary(dir, &summary, &summary_problem);
    const bool exited = WIFEXITED(status);
    const int code = exited ? WEXITSTATUS(status) : -1;
    const int signal_number = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    const bool stopped = exited && code == 5;  // plcr video's exit code when it was stopped by a signal
    r.attempts = c->attempts;
    r.seconds = c->seconds_before;
    r.frames = has_summary ? summary.frames : 0;
    r.tracks = has_summary ? summary.tracks : 0;
    r.error.clear();
    ClipRecord record;
    if (exited && code == 0 && has_summary && summary.status == "complete") {
      r.status = ClipStatus::kComplete;
      // Every output as it is now, so that a resume can tell one that went or changed.
      for (const std::string& name : summary.outputs) {
        OutputFileState state;
        if (!StatOutputFile(dir.string(), name, &state)) {
          r.status = ClipStatus::kFailed;
          r.error = fmt::format("{}/summary.json lists {}, which is not in the folder", dir.string(), name);
          break;
        }
        record.outputs.push_back(state);
      }
      OutputFileState state;
      if (StatOutputFile(dir.string(), "summary.json", &state)) record.outputs.push_back(state);
    } else if ((c->signalled || g_batch_stop.load()) &&
               (stopped || summary.status == "interrupted" || signal_number == SIGTERM || signal_number == SIGINT)) {
      r.status = ClipStatus::kInterrupted;
      r.error = "interrupted by SIGTERM/SIGINT";
    } else {
      r.status = ClipStatus::kFailed;
    }
    if (r.status == ClipStatus::kFailed) {
      if (r.error.empty())
        r.error = WhyFailed(dir, exited, code, signal_number, has_summary ? &summary : nullptr, summary_problem);
      if (c->attempts <= options_.retries && !g_batch_stop.load()) {
        if (progress_enabled())
          std::fprintf(stderr, "batch: %s failed (%s), trying again (log: %s)\n", clip.name.c_str(), r.error.c_str(),
                       (dir / kLogFile).c_str());
        if (Start(c)) return true;
        return false;  // Start recorded the failure
      }
    }
    record.status = r.status;
    record.error = r.error;
    record.seconds = r.seconds;
    record.attempts = r.attempts;
    record.keypoints = clip.keypoints;
    record.video = clip.video;
    record.arguments = clip.arguments;
    record.options_fingerprint = has_summary ? summary.options_fingerprint : std::string();
    WriteRecord(clip, record);
    Finished(r);
    return false;
  }

  // The reason of a failed attempt, the clip's own words first.
  static std::string WhyFailed(const fs::path& dir, bool exited, int code, int signal_number,
                               const VideoSummaryFile* summary, const std::string& summary_problem) {
    if (signal_number != 0)
      return fmt::format("killed by signal {} ({}) from outside the batch", signal_number, strsignal(signal_number));
    if (exited && code == 5) return "stopped by a SIGINT/SIGTERM from outside the batch (exit code 5)";
    std::string why = LastErrorInLog(dir / kLogFile);
    if (why.empty() && summary && !summary->error.empty()) why = summary->error;
    if (exited && code == 0)  // plcr video said it succeeded, but its summary does not say complete
      return summary ? fmt::format("exit code 0, but summary.json says '{}'", summary->status)
                     : fmt::format("exit code 0, but {}", summary_problem);
    if (why.empty()) return fmt::format("plcr video exited with code {}", code);
    return fmt::format("exit code {}: {}", code, why);
  }

  bool progress_enabled() const { return static_cast<bool>(progress_); }

  void WriteRecord(const BatchClip& clip, const ClipRecord& record) {
    try {
      WriteFileAtomically((fs::path(options_.out_dir) / clip.name / kRecordFile).string(),
                          record.ToJson(clip.name).dump(2) + "\n");
    } catch (const std::exception& e) {
      // Without a record the clip is simply run again next time.
      std::fprintf(stderr, "batch: %s\n", e.what());
    }
  }

  void Finished(const ClipResult& r) {
    ++done_;
    if (progress_) progress_(r, done_, static_cast<int>(summary_.clips.size()));
  }

  const BatchOptions& options_;
  BatchProgress progress_;
  std::string executable_;
  int threads_ = 1;
  int done_ = 0;
  BatchSummary summary_;
};

}  // namespace

const char* ClipStatusName(ClipStatus status) {
  switch (status) {
    case ClipStatus::kComplete: return "complete";
    case ClipStatus::kFailed: return "failed";
    case ClipStatus::kSkipped: return "skipped";
    case ClipStatus::kInterrupted: return "interrupted";
    case ClipStatus::kPending: return "pending";
  }
  return "pending";
}

std::optional<ClipStatus> ClipStatusFromName(const std::string& name) {
  for (ClipStatus s : {ClipStatus::kComplete, ClipStatus::kFailed, ClipStatus::kSkipped, ClipStatus::kInterrupted,
                       ClipStatus::kPending})
    if (name == ClipStatusName(s)) return s;
  return std::nullopt;
}
std::string BatchExecutable(const BatchOptions& options) {
  if (!options.executable.empty()) return options.executable;
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("/proc/self/exe") : p.string();
}

void RequestBatchStop() { g_batch_stop.store(true); }

bool BatchOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (manifest.empty()) return fail("--manifest is required");
  if (out_dir.empty()) return fail("--out is required");
  if (jobs < 1 || jobs > 256) return fail(fmt::format("--jobs must be in [1, 256], got {}", jobs));
  if (threads_per_clip < 0 || threads_per_clip > 1024)
    return fail(fmt::format("--threads-per-clip must be in [0, 1024], got {}", threads_per_clip));
  if (task_index < -1) return fail(fmt::format("--task-index must be >= 0, got {}", task_index));
  if (chunk < 1) return fail(fmt::format("--chunk must be >= 1, got {}", chunk));
  if (retries < 0 || retries > 10) return fail(fmt::format("--retries must be in [0, 10], got {}", retries));
  return true;
}

int BatchSummary::Count(ClipStatus status) const {
  return static_cast<int>(
      std::count_if(clips.begin(), clips.end(), [status](const ClipResult& c) { return c.status == status; }));
}

bool BatchSummary::AllDone() const {
  return Count(ClipStatus::kComplete) + Count(ClipStatus::kSkipped) == static_cast<int>(clips.size());
}

nlohmann::json BatchSummary::ToJson() const {
  nlohmann::json j;
  j["clips"] = nlohmann::json::array();
  int frames = 0;
  double seconds = 0;
  for (const ClipResult& c : clips) {
    j["clips"].push_back(ClipToJson(c));
    frames += c.frames;
    seconds += c.seconds;
  }
  j["totals"] = {{"clips", clips.size()},
                 {"complete", Count(ClipStatus::kComplete)},
                 {"skipped", Count(ClipStatus::kSkipped)},
                 {"failed", Count(ClipStatus::kFailed)},
                 {"interrupted", Count(ClipStatus::kInterrupted)},
                 {"pending", Count(ClipStatus::kPending)},
                 {"frames", frames},
                 {"seconds", seconds}};
  j["interrupted"] = interrupted;
  j["wall_seconds"] = wall_seconds;
  return j;
}

std::string BatchSummary::ToCsv() const {
  std::string s = "name,status,frames,tracks,error,seconds\n";
  int frames = 0, tracks = 0;
  double seconds = 0;
  for (const ClipResult& c : clips) {
    s += fmt::format("{},{},{},{},{},{:.3f}\n", CsvField(c.name), ClipStatusName(c.status), c.frames, c.tracks,
                     CsvField(c.error), c.seconds);
    frames += c.frames;
    tracks += c.tracks;
    seconds += c.seconds;
  }
  s += fmt::format("(total),{} complete; {} skipped; {} failed; {} interrupted; {} pending,{},{},,{:.3f}\n",
                   Count(ClipStatus::kComplete), Count(ClipStatus::kSkipped), Count(ClipStatus::kFailed),
                   Count(ClipStatus::kInterrupted), Count(ClipStatus::kPending), frames, tracks, seconds);
  return s;
}

int NumTasks(int clips, int chunk) { return (clips + chunk - 1) / std::max(1, chunk); }

std::vector<BatchClip> SelectClips(const std::vector<BatchClip>& clips, int task_index, int chunk) {
  if (task_index < 0) return clips;
  const int tasks = NumTasks(static_cast<int>(clips.size()), chunk);
  if (task_index >= tasks)
    throw OptionError("--task-index", fmt::format("{} is past the last task, {} ({} clips, {} per task)", task_index,
                                                  tasks - 1, clips.size(), chunk));
  const size_t begin = static_cast<size_t>(task_index) * static_cast<size_t>(chunk);
  const size_t end = std::min(clips.size(), begin + static_cast<size_t>(chunk));
  return std::vector<BatchClip>(clips.begin() + static_cast<std::ptrdiff_t>(begin),
                                clips.begin() + static_cast<std::ptrdiff_t>(end));
}

nlohmann::json BatchPlanJson(const BatchOptions& options, const std::vector<BatchClip>& clips) {
  nlohmann::json plan;
  plan["manifest"] = fs::absolute(options.manifest).lexically_normal().string();
  plan["clips"] = nlohmann::json::array();
  for (const BatchClip& c : clips)
    plan["clips"].push_back({{"name", c.name},
                             {"keypoints", c.keypoints},
                             {"video", c.video},
                             {"arguments", c.arguments},
                             {"line", c.line}});
  return plan;
}

void WriteBatchPlan(const BatchOptions& options, const std::vector<BatchClip>& clips) {
  const nlohmann::json plan = BatchPlanJson(options, clips);
  CreateOutputFolder(options.out_dir);
  const std::string path = (fs::path(options.out_dir) / kPlanFile).string();
  // Tasks of one array write the same plan; only a different one is written.
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    try {
      if (nlohmann::json::parse(ReadFileToString(path)) == plan) return;
    } catch (const std::exception&) {  // unreadable or not JSON: written anew
    }
  }
  WriteFileAtomically(path, plan.dump(2) + "\n");
}

BatchSummary RunBatch(const BatchOptions& options, const VideoArgumentCheck& check, const BatchProgress& progress) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("batch", why);
  const std::vector<BatchClip> all = ReadBatchManifest(options.manifest, options.video_arguments, check);
  CheckClipFolders(all, options.out_dir);
  const std::vector<BatchClip> clips = SelectClips(all, options.task_index, options.chunk);
  CreateOutputFolder(options.out_dir);
  // A whole batch owns OUT; the tasks of an array share it (each clip's folder
  // is locked by its plcr video run).
  std::unique_ptr<FolderLock> lock;
  if (options.task_index < 0) lock = std::make_unique<FolderLock>(options.out_dir);
  WriteBatchPlan(options, all);
  BatchRunner runner(options, progress);
  BatchSummary summary = runner.Run(clips);
  if (options.task_index < 0) WriteSummaryFiles(options.out_dir, summary);
  return summary;
}

BatchSummary MergeBatch(const std::string& out_dir) {
  const std::string plan_path = (fs::path(out_dir) / kPlanFile).string();
  const std::vector<BatchClip> clips = ParseBatchPlan(ReadFileToString(plan_path), plan_path);
  Timer wall;
  BatchSummary summary;
  std::unique_ptr<FolderLock> lock = std::make_unique<FolderLock>(out_dir);
  for (const BatchClip& clip : clips) {
    ClipResult r;
    r.name = clip.name;
    const fs::path dir = fs::path(out_dir) / clip.name;
    const std::string record_path = (dir / kRecordFile).string();
    std::error_code ec;
    if (!fs::exists(record_path, ec)) {
      r.status = ClipStatus::kPending;
      r.error = "no batch.json: not run (or still running)";
      summary.clips.push_back(r);
      continue;
    }
    try {
      const ClipRecord record = ParseClipRecord(ReadFileToString(record_path), record_path);
      r.status = record.status;
      r.error = record.error;
      r.seconds = record.seconds;
      r.attempts = record.attempts;
      VideoSummaryFile video_summary;
      std::string problem;
      if (ReadVideoSummary(dir, &video_summary, &problem)) {
        r.frames = video_summary.frames;
        r.tracks = video_summary.tracks;
      }
    } catch (const InputError& e) {
      r.status = ClipStatus::kFailed;
      r.error = e.what();
    }
    // Complete once is complete now only if the resume test still says so.
    if (r.status == ClipStatus::kComplete || r.status == ClipStatus::kSkipped) {
      if (const std::string why = WhyNotComplete(clip, dir.string(), &r); !why.empty()) {
        r.status = ClipStatus::kPending;
        r.error = "was complete, but " + why + ": the next run redoes it";
      } else {
        r.status = ClipStatus::kComplete;
      }
    }
    summary.clips.push_back(r);
  }
  summary.wall_seconds = wall.Seconds();
  WriteSummaryFiles(out_dir, summary);
  return summary;
}

}  // namespace plcr
