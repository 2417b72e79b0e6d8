// `plcr batch`: many clips, each a `plcr video` run in a child process of the
// same executable (a crash of one clip does not take the batch down, SIGTERM is
// forwarded), N at a time on this machine, or one clip (chunk) per Slurm array
// task. Each clip writes into OUT/<name>/: the video outputs, log.txt (the
// child's stdout and stderr) and batch.json (the batch's record of the clip).
// Resumable: a clip is skipped when its summary.json says "complete", its
// "fingerprint" inputs (path, size, mtime) are those on disk now, and batch.json
// says it was made with the same plcr video arguments and options fingerprint.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace plcr {

// One row of the manifest.
struct BatchClip {
  std::string name;       // folder under --out (the "out" column, else the keypoints' file or folder name)
  std::string keypoints;  // absolute (relative paths are of the manifest's folder)
  std::string video;      // absolute, "" = none
  // The clip's plcr video options: "--<column>=<value>" per non-empty option
  // column (underscores as dashes), then the options common to every clip.
  std::vector<std::string> arguments;
  int line = 0;  // in the manifest, 1-based
};

// Checks one plcr video argument list (CLI11 parse); "" = fine, else why.
using VideoArgumentCheck = std::function<std::string(const std::vector<std::string>& arguments)>;

// Reads the manifest: a header line with a "keypoints" column, optional "video"
// and "out", any other column an option of plcr video; '#' lines and blank
// lines are skipped; fields may be double-quoted; a UTF-8 byte order mark is
// skipped. Throws InputError naming the file, the line and the field
// ("clips.csv:4: field 'fps': ..."). With a check, each option cell, the
// options after -- and each clip's whole argument list are checked as plcr
// video checks them; an option both in a column and after -- is refused.
std::vector<BatchClip> ReadBatchManifest(const std::string& path, const std::vector<std::string>& common_arguments,
                                         const VideoArgumentCheck& check = nullptr);
// The same on the manifest's text (path names it in errors and is the base of
// relative paths); check_files = false does not look for the inputs (fuzzing).
std::vector<BatchClip> ParseBatchManifest(const std::string& text, const std::string& path,
                                          const std::vector<std::string>& common_arguments,
                                          const VideoArgumentCheck& check, bool check_files);

// A clip's folder name: letters, digits, '_', '-', '.', not starting with '.'.
bool IsClipFolderName(const std::string& name);
// The batch's own files in OUT (batch_summary.json/.csv, batch_plan.json, slurm): no clip may be named so.
bool IsBatchFileName(const std::string& name);
// Throws OptionError when a clip's folder under out_dir and one of its input
// folders hold each other (the outputs would be written among the inputs).
void CheckClipFolders(const std::vector<BatchClip>& clips, const std::string& out_dir);

struct BatchOptions {
  std::string manifest;                      // clips.csv
  std::string out_dir;                       // OUT: one folder per clip, batch_summary.{json,csv}
  std::vector<std::string> video_arguments;  // plcr video options given to every clip (after --)
  int jobs = 1;                              // clips at a time
  int threads_per_clip = 0;                  // plcr video --threads; 0 = max(1, cores / jobs)
  int task_index = -1;                       // >= 0: only chunk task_index (a Slurm array task)
  int chunk = 1;                             // clips per task
  int retries = 1;                           // a failed clip is run again this many times
  std::string executable;                    // the plcr to run clips with; "" = this one (/proc/self/exe)
  bool Check(std::string* error) const;
};
// The plcr the clips run with: options.executable, else this one (/proc/self/exe resolved).
std::string BatchExecutable(const BatchOptions& options);

enum class ClipStatus { kComplete, kFailed, kSkipped, kInterrupted, kPending };
const char* ClipStatusName(ClipStatus status);  // "complete", "failed", "skipped", "interrupted", "pending"
std::optional<ClipStatus> ClipStatusFromName(const std::string& name);

struct ClipResult {
  std::string name;
  ClipStatus status = ClipStatus::kPending;
  int frames = 0, tracks = 0;
  std::string error;   // why it failed ("" otherwise)
  double seconds = 0;  // wall time of its runs in this batch (0 when skipped)
  int attempts = 0;
};

struct BatchSummary {
  std::vector<ClipResult> clips;  // in manifest order (of the clips this run was given)
  double wall_seconds = 0;
  bool interrupted = false;  // stopped by RequestBatchStop (SIGINT/SIGTERM)
  int Count(ClipStatus status) const;
  bool AllDone() const;           // every clip complete or skipped
  nlohmann::json ToJson() const;  // {"clips": [...], "totals": {...}, "wall_seconds"}
  std::string ToCsv() const;      // name,status,frames,tracks,error,seconds (+ a "total" row)
};

// Called once per clip when it is finished (done = clips finished so far).
using BatchProgress = std::function<void(const ClipResult& clip, int done, int total)>;

// The clips of task `task_index` (all when task_index < 0): [index * chunk, (index + 1) * chunk).
std::vector<BatchClip> SelectClips(const std::vector<BatchClip>& clips, int task_index, int chunk);
int NumTasks(int clips, int chunk);

// Runs the clips of options (all, or those of options.task_index). Without a
// task index, OUT is locked (FolderLock) and batch_summary.{json,csv} written;
// a task writes only its clips' folders (tasks share OUT; --merge sums up).
// Every run writes OUT/batch_plan.json (the clip list, for --merge).
BatchSummary RunBatch(const BatchOptions& options, const VideoArgumentCheck& check = nullptr,
                      const BatchProgress& progress = nullptr);

// batch_summary.{json,csv} of OUT from the clips' folders and OUT/batch_plan.json
// (a clip never run is "pending"); writes them and returns the summary.
BatchSummary MergeBatch(const std::string& out_dir);

struct SlurmOptions {
  int array_limit = 8;  // tasks running at once (%limit)
  int cpus_per_task = 2;
  std::string mem = "4G";         // per task
  std::string time = "01:00:00";  // per task
  std::string partition;          // "" = the cluster's default
  std::string job_name = "plcr-batch";
  bool Check(std::string* error) const;
};

// The sbatch script of `clips` clips (an array of NumTasks(clips, chunk) tasks),
// each running `plcr batch ... --task-index $SLURM_ARRAY_TASK_ID`, its output in
// OUT/slurm/<job>_<task>.out (the folder must exist when the job starts).
std::string SlurmScript(const BatchOptions& options, const SlurmOptions& slurm, int clips);
// Throws OutputError unless the script may be written at path: a new file, or
// one plcr batch --slurm-script wrote (never the manifest, a plan or another
// file), not a clip's folder or a batch file in OUT, in a writable folder.
void CheckSlurmScriptPath(const std::string& path, const BatchOptions& options, const std::vector<BatchClip>& clips);
// OUT/batch_plan.json: the clip list --merge reads (written atomically).
void WriteBatchPlan(const BatchOptions& options, const std::vector<BatchClip>& clips);

// Asks a running batch to stop (async-signal-safe): SIGTERM goes to the running
// clips, no other clip starts; they are listed "interrupted" / "pending".
void RequestBatchStop();

}  // namespace plcr
