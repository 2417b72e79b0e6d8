// The sbatch script of plcr batch --slurm-script (docs/batch.md "On a Slurm cluster").
#include "batch/batch.h"

#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

namespace plcr {
namespace {

namespace fs = std::filesystem;

constexpr const char* kScriptMark = "#!/bin/bash\n# Written by plcr batch --slurm-script";

std::string ShellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+@%") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// A file name pattern of an #SBATCH line: sbatch splits the line at blanks
// unless quoted, and expands %x in it: the path's own '%' doubled, quoted, '"'
// and '\\' escaped.
std::string SbatchPath(const std::string& path) {
  std::string q = "\"";
  for (char c : path) {
    if (c == '%')
      q += "%%";
    else if (c == '"' || c == '\\')
      q += std::string("\\") + c;
    else
      q += c;
  }
  return q + "\"";
}

}  // namespace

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
  if (!partition.empty() && !plain(partition))
    return fail(fmt::format("--partition: '{}' is not a partition name", partition));
  if (!plain(job_name)) return fail(fmt::format("--job-name: '{}' is not a plain name", job_name));
  return true;
}

std::string SlurmScript(const BatchOptions& options, const SlurmOptions& slurm, int clips) {
  const int tasks = NumTasks(clips, options.chunk);
  const std::string out = fs::absolute(options.out_dir).lexically_normal().string();
  const std::string manifest = fs::absolute(options.manifest).lexically_normal().string();
  const std::string exe = BatchExecutable(options);
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# Written by plcr batch --slurm-script: {} clips of {}, {} array task{} of {} clip{} each.\n",
                   clips, manifest, tasks, tasks == 1 ? "" : "s", options.chunk, options.chunk == 1 ? "" : "s");
  s += "# Submit with sbatch; submit it again to redo only the clips that are not complete.\n";
  s += "# Then: plcr batch --merge " + ShellQuote(out) + "\n";
  s += fmt::format("#SBATCH --job-name={}\n", slurm.job_name);
  s += fmt::format("#SBATCH --array=0-{}%{}\n", tasks - 1, slurm.array_limit);
  s += fmt::format("#SBATCH --cpus-per-task={}\n", slurm.cpus_per_task);
  s += fmt::format("#SBATCH --mem={}\n", slurm.mem);
  s += fmt::format("#SBATCH --time={}\n", slurm.time);
  if (!slurm.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", slurm.partition);
  s += fmt::format("#SBATCH --output={}\n", SbatchPath(out + "/slurm/") + "%A_%a.out");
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

void CheckSlurmScriptPath(const std::string& path, const BatchOptions& options, const std::vector<BatchClip>& clips) {
  CheckOutputFile(path);
  for (const std::string& p : {options.out_dir, options.manifest, BatchExecutable(options)})
    if (p.find_first_of("\n\r") != std::string::npos)
      throw OptionError("--slurm-script",
                        fmt::format("'{}' holds a line break: it cannot go into a script", PrintableText(p)));
  std::error_code ec;
  if (fs::exists(path, ec)) {
    std::ifstream in(path, std::ios::binary);
    std::string start(std::char_traits<char>::length(kScriptMark), '\0');
    in.read(start.data(), static_cast<std::streamsize>(start.size()));
    if (!fs::is_regular_file(path, ec) || !in || start != kScriptMark)
      throw OutputError(path,
                        "exists and is not a script plcr batch --slurm-script wrote: it is left alone; remove it "
                        "or give another file");
  }
  if (SamePath(path, options.manifest)) throw OutputError(path, "is the manifest: give another file");
  const fs::path parent = fs::absolute(path).parent_path(), name = fs::path(path).filename();
  if (SamePath(parent.string(), options.out_dir)) {
    if (IsBatchFileName(name.string()))
      throw OutputError(path, "is a file of the batch's own in --out: give another file");
    for (const BatchClip& c : clips)
      if (c.name == name.string())
        throw OutputError(path, fmt::format("is the folder of clip '{}': give another file", c.name));
  }
}

}  // namespace plcr
