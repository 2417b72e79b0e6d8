// plcr lift: the long 2D keypoint CSV in, one 3D pose per (frame, track) out.
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/progress.h"
#include "io/keypoints_csv.h"
#include "io/mapping_file.h"
#include "io/model_file.h"
#include "reconstruct/methods.h"
#include "reconstruct/reconstruct.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"
#include "util/parallel.h"
#include "util/timer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <thread>

namespace plcr {
namespace {

struct LiftArgs {
  std::string model_path;
  std::string input;
  std::string output;
  std::string method = "default";
  std::string mapping = "none";
  double min_confidence = 0.0;
  bool warm_start = false;
  int threads = 0;
  bool quiet = false;
  double progress_interval = 5;
};

int RunLift(const LiftArgs& args) {
  ReconstructOptions options;
  std::string why;
  if (!ReconstructOptionsForMethod(args.method, &options, &why)) throw OptionError("--method", why);
  if (!(args.min_confidence >= 0 && args.min_confidence <= 1))
    throw OptionError("--min-confidence", fmt::format("must be in [0, 1] (a detector's confidence), got {}", args.min_confidence));
  if (args.threads < 0) throw OptionError("--threads", "must be >= 0 (0 = all cores)");
  if (!(args.progress_interval > 0 && args.progress_interval <= 3600))
    throw OptionError("--progress-interval", fmt::format("must be in (0, 3600] seconds, got {}", args.progress_interval));
  // Before the work: the output can be written and is not the input.
  if (SamePath(args.input, args.output))
    throw OptionError("--output", fmt::format("{} is the --input {}: it would be overwritten; write to another file",
                                              args.output, args.input));
  CheckOutputFile(args.output);
  // The CSV's joints are plcr's own; a mapping file says where a detector's sat (e.g. models/mapping-body25.json).
  if (args.mapping != "none") {
    if (args.mapping == "auto")
      throw OptionError("--mapping", "lift reads plcr's 18 joints, not a detector's layout: give none or a mapping file");
    KeypointMappingFile m = ReadKeypointMapping(args.mapping);
    options.keypoint_offsets = m.offsets;
  }
  const std::string model_path = ResolveModelPath(args.model_path);
  const ReconstructionModel model(ReadModel(model_path));
  std::vector<TrackFrame> frames = ReadKeypointsCsv(args.input);
  for (TrackFrame& f : frames)
    for (int l = 0; l < kNumJoints; ++l)
      if (f.observation.weights[l] < args.min_confidence || f.observation.weights[l] <= 0) f.observation.weights[l] = 0;
  // Tracks are contiguous (sorted by track, then frame): serial within a track, parallel across.
  std::vector<std::pair<size_t, size_t>> tracks;
  for (size_t i = 0; i < frames.size();) {
    size_t j = i;
    while (j < frames.size() && frames[j].track == frames[i].track) ++j;
    tracks.emplace_back(i, j);
    i = j;
  }
  std::vector<ReconstructResult> results(frames.size());
  Timer timer;
  const int threads = ResolveThreads(args.threads);
  ProgressLine line("lift", "frames", args.quiet, args.progress_interval);
  const int64_t total = static_cast<int64_t>(frames.size());
  // At most `threads` threads, the PMP runs inside Reconstruct included: an arena of that many.
  RunInArena(threads, [&] {
    ParallelForInCurrentArena(static_cast<int>(tracks.size()), [&](int t) {
      const WarmStart* warm = nullptr;
      WarmStart previous;
      for (size_t i = tracks[t].first; i < tracks[t].second; ++i) {
        const bool ok = Reconstruct(options, model, frames[i].observation, &results[i], warm);
        line.Add(total);
        if (ok && args.warm_start) {
          previous.anchor_node = results[i].anchor_node;
          previous.camera = results[i].camera;
          warm = &previous;
        } else if (!ok) {
          warm = nullptr;  // start cold after a failed frame
        }
      }
    });
  });
  line.Finish();
  std::string out = "frame,track,joint,x,y,z,reprojection_error,anchor,status\n";
  int failed = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const ReconstructResult& r = results[i];
    failed += r.success ? 0 : 1;
    for (int l = 0; l < kNumJoints; ++l) {
      const Eigen::Vector3d p = r.joints_in_model.col(l);
      out += fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{},{}\n", frames[i].frame, frames[i].track, JointName(l),
                         p.x(), p.y(), p.z(), r.reprojection_rmse, r.anchor_node, r.success ? "ok" : TerminationName(r.termination));
    }
  }
  WriteFileAtomically(args.output, out);
  if (!args.quiet)
    std::fprintf(stderr, "lift: %zu frames in %zu tracks, %d failed, method %s, %.2f s (%.0f frames/s); wrote %s\n",
                 frames.size(), tracks.size(), failed, args.method.c_str(), timer.Seconds(),
                 frames.size() / std::max(timer.Seconds(), 1e-9), args.output.c_str());
  return kExitOk;
}

}  // namespace

CommandRunner AddLiftCommand(CLI::App& app) {
  auto args = std::make_shared<LiftArgs>();
  app.add_option("--model", args->model_path, "model file or bundled model name (default, wide-research; default: default)");
  app.add_option("--input,-i", args->input,
                 fmt::format("2D keypoints: CSV frame,track,joint,x,y,confidence (frames 0 to {}, at most {} MiB)",
                             kMaxFrameNumber, kMaxKeypointFileBytes >> 20))
      ->required();
  app.add_option("--output,-o", args->output, "3D poses: CSV frame,track,joint,x,y,z,reprojection_error,anchor,status")
      ->required();
  std::vector<std::string> methods;
  for (const MethodPreset& m : MethodPresets()) methods.push_back(m.name);
  methods.push_back("default");
  app.add_option("--method", args->method,
                 "reconstruction method (" + JoinMethodNames(methods) + "); overrides as name:key=value")
      ->capture_default_str();
  app.add_option("--mapping", args->mapping,
                 "none, or a keypoint mapping file (plcr mapping; models/mapping-<layout>.json) when the joints are "
                 "a detector's keypoints renamed")
      ->capture_default_str();
  app.add_option("--min-confidence", args->min_confidence, "joints below this confidence count as missing")
      ->capture_default_str();
  app.add_flag("--warm-start", args->warm_start,
               "start each frame from its track's previous anchor and camera (as in video; --warm-start=false: off)");
  app.add_option("--threads", args->threads, "worker threads (0 = all cores)")->capture_default_str();
  app.add_option("--progress-interval", args->progress_interval,
                 "seconds between two progress lines when stderr is not a terminal (a log)")
      ->capture_default_str();
  app.add_flag("--quiet,-q", args->quiet, "no progress or summary on stderr");
  return [args] { return RunLift(*args); };
}

}  // namespace plcr
