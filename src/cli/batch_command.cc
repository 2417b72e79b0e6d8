// plcr batch: many clips, on this machine or as a Slurm array (docs/batch.md).
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "batch/batch.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>

namespace plcr {
namespace {

extern "C" void OnBatchStopSignal(int) { RequestBatchStop(); }

struct BatchArgs {
  BatchOptions options;
  SlurmOptions slurm;
  std::string slurm_script;
  std::string merge;
  bool task_index_given = false;
  bool quiet = false;
};

void PrintProgress(const ClipResult& c, int done, int total) {
  std::string detail;
  if (c.status == ClipStatus::kComplete)
    detail = fmt::format("{} frames, {} track{}, {:.1f} s", c.frames, c.tracks, c.tracks == 1 ? "" : "s", c.seconds);
  else if (c.status == ClipStatus::kSkipped)
    detail = fmt::format("already complete with the same inputs and options, {} frames", c.frames);
  else
    detail = fmt::format("{}{}", c.error, c.attempts > 1 ? fmt::format(" ({} attempts)", c.attempts) : "");
  std::fprintf(stderr, "batch: [%d/%d] %s: %s (%s)\n", done, total, c.name.c_str(), ClipStatusName(c.status),
               detail.c_str());
  std::fflush(stderr);
}

int ExitCodeOf(const BatchSummary& s) {
  if (s.interrupted) return kExitInterrupted;
  return s.AllDone() ? kExitOk : kExitClipsFailed;
}

void PrintTotals(const BatchSummary& s, const std::string& out_dir, bool written) {
  std::printf("batch: %zu clip%s: %d complete, %d skipped, %d failed, %d interrupted%s, %.1f s%s\n", s.clips.size(),
              s.clips.size() == 1 ? "" : "s", s.Count(ClipStatus::kComplete), s.Count(ClipStatus::kSkipped),
              s.Count(ClipStatus::kFailed), s.Count(ClipStatus::kInterrupted),
              s.Count(ClipStatus::kPending) ? fmt::format(", {} pending", s.Count(ClipStatus::kPending)).c_str() : "",
              s.wall_seconds,
              written ? fmt::format("; wrote {}/batch_summary.json and batch_summary.csv", out_dir).c_str() : "");
  for (const ClipResult& c : s.clips)
    if (c.status == ClipStatus::kFailed || (c.status == ClipStatus::kPending && !c.error.empty()))
      std::printf("%s: %s: %s\n", ClipStatusName(c.status), c.name.c_str(), c.error.c_str());
  std::fflush(stdout);
}

int RunBatchCommand(BatchArgs args) {
  if (!args.merge.empty()) {
    const BatchSummary s = MergeBatch(args.merge);
    PrintTotals(s, args.merge, true);
    return ExitCodeOf(s);
  }
  BatchOptions& o = args.options;
  if (o.manifest.empty()) throw OptionError("--manifest", "required (or --merge DIR)");
  if (o.out_dir.empty()) throw OptionError("--out", "required (or --merge DIR)");
  if (!args.task_index_given) {
    if (const char* env = std::getenv("SLURM_ARRAY_TASK_ID"); env && *env && args.slurm_script.empty()) {
      char* end = nullptr;
      errno = 0;
      const long long v = std::strtoll(env, &end, 10);
      if (*end != '\0' || v < 0 || errno == ERANGE || v > std::numeric_limits<int>::max())
        throw OptionError("SLURM_ARRAY_TASK_ID", fmt::format("not a task index (a whole number in [0, {}]): '{}'",
                                                             std::numeric_limits<int>::max(), PrintableText(env)));
      o.task_index = static_cast<int>(v);
    }
  }
  std::string why;
  if (!o.Check(&why)) throw OptionError("batch", why);
  if (!args.slurm_script.empty()) {
    if (!args.slurm.Check(&why)) throw OptionError("batch", why);
    const std::vector<BatchClip> clips = ReadBatchManifest(o.manifest, o.video_arguments, CheckVideoCommandLine);
    CheckClipFolders(clips, o.out_dir);
    CheckSlurmScriptPath(args.slurm_script, o, clips);
    WriteBatchPlan(o, clips);
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(o.out_dir) / "slurm", ec);
    if (ec) throw OutputError(o.out_dir + "/slurm", "cannot create the folder of the tasks' output: " + ec.message());
    WriteFileAtomically(args.slurm_script, SlurmScript(o, args.slurm, static_cast<int>(clips.size())));
    std::filesystem::permissions(args.slurm_script,
                                 std::filesystem::perms::owner_exec | std::filesystem::perms::group_exec,
                                 std::filesystem::perm_options::add, ec);
    const int tasks = NumTasks(static_cast<int>(clips.size()), o.chunk);
    std::printf("wrote %s: %zu clip%s, %d array task%s (sbatch %s; then plcr batch --merge %s)\n",
                args.slurm_script.c_str(), clips.size(), clips.size() == 1 ? "" : "s", tasks, tasks == 1 ? "" : "s",
                args.slurm_script.c_str(), o.out_dir.c_str());
    return kExitOk;
  }
  struct sigaction action {};
  action.sa_handler = OnBatchStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const BatchSummary s =
      RunBatch(o, CheckVideoCommandLine, args.quiet ? BatchProgress() : BatchProgress(PrintProgress));
  PrintTotals(s, o.out_dir, o.task_index < 0);
  return ExitCodeOf(s);
}

}  // namespace

CommandRunner AddBatchCommand(CLI::App& app) {
  auto args = std::make_shared<BatchArgs>();
  BatchOptions& o = args->options;
  SlurmOptions& s = args->slurm;
  app.footer(
      "Manifest: a CSV with a header line; 'keypoints' (required), 'video' and 'out' (the clip's folder under --out; "
      "default the keypoints' file name without extension), any other column a plcr video option for that clip "
      "(fps -> --fps=VALUE, one_euro_beta -> --one-euro-beta=VALUE, no_video with true/false); an empty cell leaves "
      "the option out. Paths are relative to the manifest's folder. Options for every clip go after '--': "
      "plcr batch --manifest clips.csv --out runs -- --method default --no-video.\n"
      "Each clip runs as its own 'plcr video' process into OUT/<out>/ (overlay.mp4, trajectories.csv, track_<id>.bvh, "
      "summary.json, log.txt with its output, batch.json the batch's record). A clip is skipped when its summary.json "
      "says complete with the same inputs (path, size, mtime of keypoints, video and model) and the same options; a "
      "failed clip is tried --retries more times. Writes OUT/batch_summary.json and .csv.\n"
      "Exit codes: 0 every clip complete or skipped, 5 interrupted (SIGINT/SIGTERM go to the running clips), 6 some "
      "clips failed (listed), 2/3 bad manifest or option. Cluster: docs/batch.md.");
  app.add_option("--manifest,-m", o.manifest, "the clips, a CSV (see below)");
  app.add_option("--out,-o", o.out_dir,
                 "output folder: one folder per clip, batch_summary.{json,csv}, batch_plan.json; "
                 "locked while a whole batch runs (array tasks share it)");
  app.add_option("--jobs,-j", o.jobs, "clips at a time")->capture_default_str();
  app.add_option("--threads-per-clip", o.threads_per_clip, "plcr video --threads of each clip (0 = cores / jobs)")
      ->capture_default_str();
  app.add_option("--retries", o.retries, "runs again of a failed clip")->capture_default_str();
  CLI::Option* task_index =
      app.add_option("--task-index", o.task_index,
                     "run only task I: clips [I x chunk, (I + 1) x chunk) (default: $SLURM_ARRAY_TASK_ID when set); a "
                     "task writes only its clips' folders, plcr batch --merge sums up");
  app.add_option("--chunk", o.chunk, "clips per task")->capture_default_str();
  app.add_option("--slurm-script", args->slurm_script,
                 "write an sbatch script (an array job, one task per chunk, each 'plcr batch --task-index "
                 "$SLURM_ARRAY_TASK_ID') instead of running");
  app.add_option("--array-limit", s.array_limit, "Slurm: tasks running at once (--array=0-(n-1)%limit)")
      ->capture_default_str();
  app.add_option("--cpus-per-task", s.cpus_per_task, "Slurm: cores per task (also the clip's --threads)")
      ->capture_default_str();
  app.add_option("--mem", s.mem, "Slurm: memory per task")->capture_default_str();
  app.add_option("--time", s.time, "Slurm: time limit per task")->capture_default_str();
  app.add_option("--partition", s.partition, "Slurm: partition (default: the cluster's)");
  app.add_option("--job-name", s.job_name, "Slurm: job name")->capture_default_str();
  app.add_option("--merge", args->merge,
                 "build DIR/batch_summary.{json,csv} from the clips' folders (after an array "
                 "job) instead of running");
  app.add_option("video_options", o.video_arguments, "plcr video options for every clip, after '--'");
  AddYesNoOption(app, "--quiet,-q", &args->quiet, "no line per clip on stderr");
  return [args, task_index] {
    args->task_index_given = task_index->count() > 0;
    return RunBatchCommand(*args);
  };
}

}  // namespace plcr
