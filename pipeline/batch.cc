#include "pipeline/batch.h"

#include "pipeline/fingerprint.h"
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

// Splits one CSV line (RFC 4180 quotes, no line breaks inside a field).
// Returns false on an unterminated quote.
bool SplitCsvLine(const std::string& line, std::vector<std::string>* fields) {
  fields->clear();
  std::string field;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"' && field.find_first_not_of(" \t") == std::string::npos) {
      field.clear();
      quoted = true;
    } else if (c == ',') {
      fields->push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  if (quoted) return false;
  fields->push_back(field);
  return true;
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

bool ValidName(const std::string& name) {
  if (name.empty() || name[0] == '.' || name.size() > 200) return false;
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

bool ValidColumn(const std::string& name) {
  if (name.empty() || !std::islower(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_' ||
          c == '-'))
      return false;
  return true;
}

// plcr video options the batch sets itself (per clip or per batch).
bool ReservedOption(const std::string& option) {
  for (const char* r : {"--keypoints", "-k", "--video", "--out", "-o", "--threads", "--quiet", "-q"}) {
    if (option == r || option.rfind(std::string(r) + "=", 0) == 0) return true;
  }
  return false;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The JSON of path, or null when missing or unreadable.
nlohmann::json ReadJson(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return nullptr;
  try {
    return nlohmann::json::parse(ReadText(path));
  } catch (const std::exception&) {
    return nullptr;
  }
}

int SummaryFrames(const nlohmann::json& summary) {
  if (summary.is_object() && summary.contains("timing") && summary["timing"].contains("frames") &&
      summary["timing"]["frames"].is_number_integer())
    return summary["timing"]["frames"].get<int>();
  return 0;
}

int SummaryTracks(const nlohmann::json& summary) {
  if (summary.is_object() && summary.contains("tracks") && summary["tracks"].is_object())
    return static_cast<int>(summary["tracks"].size());
  return 0;
}

std::string SummaryStatus(const nlohmann::json& summary) {
  if (summary.is_object() && summary.contains("status") && summary["status"].is_string())
    return summary["status"].get<std::string>();
  return "";
}

// True when the clip's folder holds a complete run of these inputs and options.
bool IsUpToDate(const BatchClip& clip, const fs::path& dir, ClipResult* result) {
  const nlohmann::json summary = ReadJson(dir / "summary.json");
  const nlohmann::json record = ReadJson(dir / kRecordFile);
  if (SummaryStatus(summary) != "complete" || !record.is_object()) return false;
  if (!summary.contains("fingerprint") || !summary["fingerprint"].is_object()) return false;
  const nlohmann::json& fingerprint = summary["fingerprint"];
  if (record.value("status", "") != "complete" || record.value("keypoints", "") != clip.keypoints ||
      record.value("video", "") != clip.video || record.value("arguments", nlohmann::json()) != nlohmann::json(clip.arguments) ||
      record.value("options_fingerprint", "") != fingerprint.value("options", "x"))
    return false;
  if (!fingerprint.contains("inputs") || !fingerprint["inputs"].is_array()) return false;
  bool keypoints_seen = false;
  for (const nlohmann::json& input : fingerprint["inputs"]) {
    if (!input.is_object() || !input.contains("role") || !input.contains("path")) return false;
    const std::string role = input["role"].get<std::string>(), path = input["path"].get<std::string>();
    if (role == "keypoints") keypoints_seen = path == clip.keypoints;
    if (InputFingerprint(role, path) != input) return false;
  }
  if (!keypoints_seen) return false;
  result->frames = SummaryFrames(summary);
  result->tracks = SummaryTracks(summary);
  return true;
}

// The last "plcr: error: ..." line of the clip's log (what the child said).
std::string LastErrorInLog(const fs::path& log) {
  std::istringstream in(ReadText(log));
  std::string line, last;
  while (std::getline(in, line))
    if (line.rfind("plcr: error: ", 0) == 0) last = line.substr(13);
  return last;
}

std::string ShellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+@%") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string ThisExecutable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("/proc/self/exe") : p.string();
}

nlohmann::json ClipToJson(const ClipResult& c) {
  return {{"name", c.name},     {"status", ClipStatusName(c.status)}, {"frames", c.frames}, {"tracks", c.tracks},
          {"error", c.error},   {"seconds", c.seconds},               {"attempts", c.attempts}};
}

ClipStatus StatusFromName(const std::string& s) {
  if (s == "complete") return ClipStatus::kComplete;
  if (s == "failed") return ClipStatus::kFailed;
  if (s == "skipped") return ClipStatus::kSkipped;
  if (s == "interrupted") return ClipStatus::kInterrupted;
  return ClipStatus::kPending;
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
      : options_(options), progress_(progress), executable_(options.executable.empty() ? ThisExecutable() : options.executable) {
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
      if (IsUpToDate(clips[i], fs::path(options_.out_dir) / clips[i].name, &r)) {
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
    fs::remove(dir / kRecordFile, ec);  // a stale record must not vouch for a new summary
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
    const nlohmann::json summary = ReadJson(dir / "summary.json");
    const std::string video_status = SummaryStatus(summary);
    const bool exited = WIFEXITED(status);
    const int code = exited ? WEXITSTATUS(status) : -1;
    const int signal_number = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    r.attempts = c->attempts;
    r.seconds = c->seconds_before;
    r.frames = SummaryFrames(summary);
    r.tracks = SummaryTracks(summary);
    r.error.clear();
    if (exited && code == 0 && video_status == "complete") {
      r.status = ClipStatus::kComplete;
    } else if (video_status == "interrupted" || (exited && code == 5) ||
               (c->signalled && (signal_number == SIGTERM || signal_number == SIGINT))) {
      r.status = ClipStatus::kInterrupted;
      r.error = "interrupted by SIGTERM/SIGINT";
    } else {
      r.status = ClipStatus::kFailed;
      std::string why = LastErrorInLog(dir / kLogFile);
      if (why.empty() && summary.is_object() && summary.contains("error")) why = summary["error"].get<std::string>();
      if (why.empty())
        why = signal_number ? fmt::format("killed by signal {} ({})", signal_number, strsignal(signal_number))
                            : fmt::format("plcr video exited with code {}", code);
      else if (exited)
        why = fmt::format("exit code {}: {}", code, why);
      r.error = why;
      if (c->attempts <= options_.retries && !g_batch_stop.load()) {
        if (progress_enabled())
          std::fprintf(stderr, "batch: %s failed (%s), trying again (log: %s)\n", clip.name.c_str(), why.c_str(),
                       (dir / kLogFile).c_str());
        if (Start(c)) return true;
        return false;  // Start recorded the failure
      }
    }
    WriteRecord(clip, r, summary);
    Finished(r);
    return false;
  }

  bool progress_enabled() const { return static_cast<bool>(progress_); }

  void WriteRecord(const BatchClip& clip, const ClipResult& r, const nlohmann::json& summary) {
    nlohmann::json record = ClipToJson(r);
    record["keypoints"] = clip.keypoints;
    record["video"] = clip.video;
    record["arguments"] = clip.arguments;
    record["options_fingerprint"] = summary.is_object() && summary.contains("fingerprint")
                                        ? summary["fingerprint"].value("options", "")
                                        : std::string();
    try {
      WriteFileAtomically((fs::path(options_.out_dir) / clip.name / kRecordFile).string(), record.dump(2) + "\n");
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

void RequestBatchStop() { g_batch_stop.store(true); }

std::vector<BatchClip> ReadBatchManifest(const std::string& path, const std::vector<std::string>& common_arguments,
                                         const VideoArgumentCheck& check) {
  const std::string text = ReadFileToString(path);
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  auto resolve = [&](const std::string& p) { return (fs::path(p).is_absolute() ? fs::path(p) : base / p).lexically_normal().string(); };
  const std::vector<std::string> check_base = {"--keypoints", "k.csv", "--out", "out"};
  for (const std::string& a : common_arguments)
    if (ReservedOption(a))
      throw OptionError("--", fmt::format("'{}' is set by plcr batch for every clip (keypoints, video and out from the "
                                          "manifest, --threads from --threads-per-clip)",
                                          a));
  if (check && !common_arguments.empty()) {
    std::vector<std::string> all = check_base;
    all.insert(all.end(), common_arguments.begin(), common_arguments.end());
    if (const std::string why = check(all); !why.empty())
      throw OptionError("--", "the plcr video options given to every clip: " + why);
  }
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  std::vector<std::string> header, fields;
  int keypoints_column = -1, video_column = -1, out_column = -1;
  std::vector<BatchClip> clips;
  std::map<std::string, int> names;  // name -> line
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    if (!SplitCsvLine(line, &fields)) throw InputError(FileLine(path, line_number), "a quoted field is not closed");
    for (std::string& f : fields) f = Trim(f);
    if (header.empty()) {
      header = fields;
      std::set<std::string> seen;
      for (size_t c = 0; c < header.size(); ++c) {
        const std::string& h = header[c];
        if (!seen.insert(h).second)
          throw InputError(FileLine(path, line_number), fmt::format("column '{}' appears twice", h));
        if (h == "keypoints") keypoints_column = static_cast<int>(c);
        else if (h == "video") video_column = static_cast<int>(c);
        else if (h == "out") out_column = static_cast<int>(c);
        else if (!ValidColumn(h))
          throw InputError(FileLine(path, line_number),
                           fmt::format("column {} '{}': expected keypoints, video, out or a plcr video option name "
                                       "(lower case, e.g. fps or one_euro_beta)",
                                       c + 1, h));
        else if (ReservedOption("--" + h) || h == "k" || h == "o" || h == "q")
          throw InputError(FileLine(path, line_number),
                           fmt::format("column '{}': set by plcr batch, not per clip", h));
      }
      if (keypoints_column < 0)
        throw InputError(FileLine(path, line_number), "the header has no 'keypoints' column (keypoints[,video][,out][,option...])");
      continue;
    }
    if (fields.size() != header.size())
      throw InputError(FileLine(path, line_number),
                       fmt::format("{} fields, the header has {} ({})", fields.size(), header.size(),
                                   fmt::join(header, ",")));
    BatchClip clip;
    clip.line = line_number;
    const std::string& keypoints = fields[static_cast<size_t>(keypoints_column)];
    if (keypoints.empty()) throw InputError(FileLine(path, line_number), "field 'keypoints': empty");
    clip.keypoints = resolve(keypoints);
    std::error_code ec;
    if (!fs::exists(clip.keypoints, ec))
      throw InputError(FileLine(path, line_number), fmt::format("field 'keypoints': {} does not exist", clip.keypoints));
    if (video_column >= 0 && !fields[static_cast<size_t>(video_column)].empty()) {
      clip.video = resolve(fields[static_cast<size_t>(video_column)]);
      if (!fs::is_regular_file(clip.video, ec))
        throw InputError(FileLine(path, line_number), fmt::format("field 'video': {} is not a file", clip.video));
    }
    if (out_column >= 0 && !fields[static_cast<size_t>(out_column)].empty()) {
      clip.name = fields[static_cast<size_t>(out_column)];
      if (!ValidName(clip.name))
        throw InputError(FileLine(path, line_number),
                         fmt::format("field 'out': '{}' is not a folder name (letters, digits, '_', '-', '.'; not "
                                     "starting with '.')",
                                     clip.name));
    } else {
      fs::path p(clip.keypoints);
      if (p.filename().empty()) p = p.parent_path();
      clip.name = fs::is_directory(p, ec) ? p.filename().string() : p.stem().string();
      if (!ValidName(clip.name))
        throw InputError(FileLine(path, line_number),
                         fmt::format("field 'out': empty, and the keypoints' name '{}' is not a folder name: give out",
                                     clip.name));
    }
    if (auto [it, inserted] = names.emplace(clip.name, line_number); !inserted)
      throw InputError(FileLine(path, line_number),
                       fmt::format("field 'out': '{}' is also the folder of line {}", clip.name, it->second));
    for (size_t c = 0; c < header.size(); ++c) {
      if (static_cast<int>(c) == keypoints_column || static_cast<int>(c) == video_column ||
          static_cast<int>(c) == out_column || fields[c].empty())
        continue;
      std::string option = "--" + header[c];
      std::replace(option.begin(), option.end(), '_', '-');
      const std::string argument = option + "=" + fields[c];
      if (check) {
        std::vector<std::string> one = check_base;
        one.push_back(argument);
        if (const std::string why = check(one); !why.empty())
          throw InputError(FileLine(path, line_number), fmt::format("field '{}': {}", header[c], why));
      }
      clip.arguments.push_back(argument);
    }
    clip.arguments.insert(clip.arguments.end(), common_arguments.begin(), common_arguments.end());
    clips.push_back(std::move(clip));
  }
  if (header.empty()) throw InputError(path, "empty manifest: expected a header line keypoints[,video][,out][,option...]");
  if (clips.empty()) throw InputError(path, "the manifest lists no clips");
  return clips;
}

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

bool SlurmOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (array_limit < 1) return fail(fmt::format("--array-limit must be >= 1, got {}", array_limit));
  if (cpus_per_task < 1) return fail(fmt::format("--cpus-per-task must be >= 1, got {}", cpus_per_task));
  auto plain = [](const std::string& s) {
    return !s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.:") ==
                             std::string::npos;
  };
  if (!plain(mem)) return fail(fmt::format("--mem: expected e.g. 4G or 4000M, got '{}'", mem));
  if (!plain(time)) return fail(fmt::format("--time: expected e.g. 01:00:00 or 2-00:00:00, got '{}'", time));
  if (!partition.empty() && !plain(partition)) return fail(fmt::format("--partition: '{}' is not a partition name", partition));
  if (!plain(job_name)) return fail(fmt::format("--job-name: '{}' is not a plain name", job_name));
  return true;
}

int BatchSummary::Count(ClipStatus status) const {
  return static_cast<int>(std::count_if(clips.begin(), clips.end(), [status](const ClipResult& c) { return c.status == status; }));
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

void WriteBatchPlan(const BatchOptions& options, const std::vector<BatchClip>& clips) {
  nlohmann::json plan;
  plan["manifest"] = fs::absolute(options.manifest).lexically_normal().string();
  plan["clips"] = nlohmann::json::array();
  for (const BatchClip& c : clips)
    plan["clips"].push_back({{"name", c.name}, {"keypoints", c.keypoints}, {"video", c.video},
                             {"arguments", c.arguments}, {"line", c.line}});
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  const std::string path = (fs::path(options.out_dir) / kPlanFile).string();
  // Tasks of one array write the same plan; only a different one is written.
  if (ReadJson(path) == plan) return;
  WriteFileAtomically(path, plan.dump(2) + "\n");
}

BatchSummary RunBatch(const BatchOptions& options, const VideoArgumentCheck& check, const BatchProgress& progress) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("batch", why);
  const std::vector<BatchClip> all = ReadBatchManifest(options.manifest, options.video_arguments, check);
  const std::vector<BatchClip> clips = SelectClips(all, options.task_index, options.chunk);
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (!fs::is_directory(options.out_dir)) throw OutputError(options.out_dir, "cannot create the output folder");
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
  const fs::path plan_path = fs::path(out_dir) / kPlanFile;
  const std::string text = ReadFileToString(plan_path.string());
  nlohmann::json plan;
  try {
    plan = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError(plan_path.string(), std::string("not JSON: ") + e.what());
  }
  if (!plan.contains("clips") || !plan["clips"].is_array())
    throw InputError(plan_path.string(), "field 'clips': missing or not an array");
  Timer wall;
  BatchSummary summary;
  std::unique_ptr<FolderLock> lock = std::make_unique<FolderLock>(out_dir);
  for (const nlohmann::json& c : plan["clips"]) {
    ClipResult r;
    if (!c.contains("name") || !c["name"].is_string() || !ValidName(c["name"].get<std::string>()))
      throw InputError(plan_path.string(), "field 'clips[].name': missing or not a folder name");
    r.name = c["name"].get<std::string>();
    const fs::path dir = fs::path(out_dir) / r.name;
    const nlohmann::json record = ReadJson(dir / kRecordFile);
    const nlohmann::json video_summary = ReadJson(dir / "summary.json");
    if (!record.is_object()) {
      r.status = ClipStatus::kPending;
      r.error = "no batch.json: not run (or still running)";
    } else {
      r.status = StatusFromName(record.value("status", ""));
      r.error = record.value("error", "");
      r.seconds = record.value("seconds", 0.0);
      r.attempts = record.value("attempts", 0);
      r.frames = SummaryFrames(video_summary);
      r.tracks = SummaryTracks(video_summary);
      if (r.status == ClipStatus::kComplete && SummaryStatus(video_summary) != "complete") {
        r.status = ClipStatus::kFailed;
        r.error = "batch.json says complete but summary.json does not";
      }
    }
    summary.clips.push_back(r);
  }
  summary.wall_seconds = wall.Seconds();
  WriteSummaryFiles(out_dir, summary);
  return summary;
}

std::string SlurmScript(const BatchOptions& options, const SlurmOptions& slurm, int clips) {
  const int tasks = NumTasks(clips, options.chunk);
  const std::string out = fs::absolute(options.out_dir).lexically_normal().string();
  const std::string manifest = fs::absolute(options.manifest).lexically_normal().string();
  const std::string exe = options.executable.empty() ? ThisExecutable() : options.executable;
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# Written by plcr batch --slurm-script: {} clips of {}, {} array task{} of {} clip{} each.\n", clips,
                   manifest, tasks, tasks == 1 ? "" : "s", options.chunk, options.chunk == 1 ? "" : "s");
  s += "# Submit with sbatch; submit it again to redo only the clips that are not complete.\n";
  s += "# Then: plcr batch --merge " + ShellQuote(out) + "\n";
  s += fmt::format("#SBATCH --job-name={}\n", slurm.job_name);
  s += fmt::format("#SBATCH --array=0-{}%{}\n", tasks - 1, slurm.array_limit);
  s += fmt::format("#SBATCH --cpus-per-task={}\n", slurm.cpus_per_task);
  s += fmt::format("#SBATCH --mem={}\n", slurm.mem);
  s += fmt::format("#SBATCH --time={}\n", slurm.time);
  if (!slurm.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", slurm.partition);
  s += fmt::format("#SBATCH --output={}/slurm/%A_%a.out\n", out);
  s += "set -eu\n";
  std::string command = ShellQuote(exe) + " batch --manifest " + ShellQuote(manifest) + " --out " + ShellQuote(out) +
                        " --task-index \"$SLURM_ARRAY_TASK_ID\"" + fmt::format(" --chunk {}", options.chunk) +
                        " --jobs 1 --threads-per-clip \"${SLURM_CPUS_PER_TASK:-" + std::to_string(slurm.cpus_per_task) +
                        "}\"" + fmt::format(" --retries {}", options.retries);
  if (!options.video_arguments.empty()) {
    command += " --";
    for (const std::string& a : options.video_arguments) command += " " + ShellQuote(a);
  }
  s += "exec " + command + "\n";
  return s;
}

}  // namespace plcr
