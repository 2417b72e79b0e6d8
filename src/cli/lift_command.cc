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
#include "util/text.h"
#include "util/timer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <map>
#include <memory>
#include <thread>

namespace plcr {
namespace {

// SIGINT / SIGTERM: the threads stop after their current frame, nothing is written, exit 5.
std::atomic<bool> g_lift_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler stores to it");
extern "C" void OnLiftStopSignal(int) { g_lift_stop.store(true, std::memory_order_relaxed); }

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

// The flags checked, before the work (the output can be written and is not
// the input), and the reconstruction options with the mapping file's offsets.
ReconstructOptions LiftOptions(const LiftArgs& args) {
  ReconstructOptions options;
  std::string why;
  if (!ReconstructOptionsForMethod(args.method, &options, &why)) throw OptionError("--method", why);
  if (!(args.min_confidence >= 0 && args.min_confidence <= 1))
    throw OptionError("--min-confidence",
                      fmt::format("must be in [0, 1] (a detector's confidence), got {}", args.min_confidence));
  if (args.threads < 0) throw OptionError("--threads", "must be >= 0 (0 = all cores)");
  if (!(args.progress_interval > 0 && args.progress_interval <= 3600))
    throw OptionError("--progress-interval",
                      fmt::format("must be in (0, 3600] seconds, got {}", args.progress_interval));
  if (SamePath(args.input, args.output))
    throw OptionError("--output", fmt::format("{} is the --input {}: it would be overwritten; write to another file",
                                              args.output, args.input));
  CheckOutputFile(args.output);
  // The CSV's joints are plcr's own; a mapping file says where a detector's sat (e.g. models/mapping-body25.json).
  if (args.mapping != "none") {
    if (args.mapping == "auto")
      throw OptionError("--mapping",
                        "lift reads plcr's 18 joints, not a detector's layout: give none or a mapping file");
    KeypointMappingFile m = ReadKeypointMapping(args.mapping);
    options.keypoint_offsets = m.offsets;
  }
  return options;
}

// The CSV's frames, the joints under --min-confidence missing.
std::vector<TrackFrame> ReadLiftFrames(const LiftArgs& args) {
  ConfidenceClamps clamps;
  std::vector<TrackFrame> frames = ReadKeypointsCsv(args.input, &clamps);
  if (clamps.count > 0) PrintWarning(args.input + ": " + clamps.Warning());
  for (TrackFrame& f : frames)
    for (int l = 0; l < kNumJoints; ++l)
      if (f.observation.weights[l] < args.min_confidence || f.observation.weights[l] <= 0) f.observation.weights[l] = 0;
  return frames;
}

// Tracks are contiguous (sorted by track, then frame): each one's [begin, end) of frames.
std::vector<std::pair<size_t, size_t>> TrackRanges(const std::vector<TrackFrame>& frames) {
  std::vector<std::pair<size_t, size_t>> tracks;
  for (size_t i = 0; i < frames.size();) {
    size_t j = i;
    while (j < frames.size() && frames[j].track == frames[i].track) ++j;
    tracks.emplace_back(i, j);
    i = j;
  }
  return tracks;
}

void InstallLiftStopHandler() {
  struct sigaction action {};
  action.sa_handler = OnLiftStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// Every frame reconstructed: serial within a track (warm-started from the
// previous frame with --warm-start), parallel across, in an arena of at
// most `threads` (the PMP runs inside Reconstruct included). Returns the
// frames done (all of them unless stopped).
int64_t LiftTracks(const LiftArgs& args, const ReconstructOptions& options, const ReconstructionModel& model,
                   const std::vector<TrackFrame>& frames, const std::vector<std::pair<size_t, size_t>>& tracks,
                   std::vector<ReconstructResult>* results) {
  std::atomic<int64_t> done{0};
  const int threads = ResolveThreads(args.threads);
  ProgressLine line("lift", "frames", args.quiet, args.progress_interval);
  const int64_t total = static_cast<int64_t>(frames.size());
  RunInArena(threads, [&] {
    ParallelForInCurrentArena(static_cast<int>(tracks.size()), [&](int t) {
      const WarmStart* warm = nullptr;
      WarmStart previous;
      for (size_t i = tracks[t].first; i < tracks[t].second; ++i) {
        if (g_lift_stop.load(std::memory_order_relaxed)) return;
        const bool ok = Reconstruct(options, model, frames[i].observation, &(*results)[i], warm);
        done.fetch_add(1, std::memory_order_relaxed);
        line.Add(total);
        if (ok && args.warm_start) {
          previous.anchor_node = (*results)[i].anchor_node;
          previous.camera = (*results)[i].camera;
          warm = &previous;
        } else if (!ok) {
          warm = nullptr;  // start cold after a failed frame
        }
      }
    });
  });
  line.Finish();
  return done.load();
}

// The output CSV, one row per frame and joint; *failed counts the failed frames.
std::string LiftCsv(const std::vector<TrackFrame>& frames, const std::vector<ReconstructResult>& results, int* failed) {
  std::string out = "frame,track,joint,x,y,z,reprojection_error,anchor,status\n";
  for (size_t i = 0; i < frames.size(); ++i) {
    const ReconstructResult& r = results[i];
    *failed += r.success ? 0 : 1;
    for (int l = 0; l < kNumJoints; ++l) {
      const Eigen::Vector3d p = r.joints_in_model.col(l);
      out += fmt::format("{},{},{},{},{},{},{},{},{}\n", frames[i].frame, frames[i].track, JointName(l),
                         FormatFixed(p.x(), 4), FormatFixed(p.y(), 4), FormatFixed(p.z(), 4),
                         FormatFixed(r.reprojection_rmse, 4), r.anchor_node,
                         r.success ? "ok" : TerminationName(r.termination));
    }
  }
  return out;
}

int RunLift(const LiftArgs& args) {
  const ReconstructOptions options = LiftOptions(args);
  const std::string model_path = ResolveModelPath(args.model_path);
  const ReconstructionModel model(ReadModel(model_path));
  const std::vector<TrackFrame> frames = ReadLiftFrames(args);
  const std::vector<std::pair<size_t, size_t>> tracks = TrackRanges(frames);
  std::vector<ReconstructResult> results(frames.size());
  InstallLiftStopHandler();
  Timer timer;
  const int64_t done = LiftTracks(args, options, model, frames, tracks, &results);
  if (g_lift_stop.load(std::memory_order_relaxed)) {
    // The output is written whole or not at all: rows for some frames only would look like a complete result.
    std::fprintf(stderr, "lift: interrupted after %lld of %lld frames: %s not written\n", static_cast<long long>(done),
                 static_cast<long long>(frames.size()), args.output.c_str());
    return kExitInterrupted;
  }
  int failed = 0;
  WriteFileAtomically(args.output, LiftCsv(frames, results, &failed));
  if (!args.quiet)
    std::fprintf(stderr, "lift: %s in %s, %d failed, method %s, %.2f s (%.0f frames/s); wrote %s\n",
                 Plural(static_cast<int64_t>(frames.size()), "frame").c_str(),
                 Plural(static_cast<int64_t>(tracks.size()), "track").c_str(), failed, args.method.c_str(),
                 timer.Seconds(), frames.size() / std::max(timer.Seconds(), 1e-9), args.output.c_str());
  return kExitOk;
}

}  // namespace

CommandRunner AddLiftCommand(CLI::App& app) {
  auto args = std::make_shared<LiftArgs>();
  AddModelOption(app, &args->model_path);
  app.add_option("--input,-i", args->input,
                 fmt::format("2D keypoints: CSV frame,track,joint,x,y,confidence (frames 0 to {}, at most {} MiB)",
                             kMaxFrameNumber, kMaxKeypointFileBytes >> 20))
      ->required();
  app.add_option("--output,-o", args->output,
                 "3D poses: CSV frame,track,joint,x,y,z,reprojection_error,anchor,status, written whole at the "
                 "end (SIGINT/SIGTERM: stopped after the frames in hand, nothing written, exit 5)")
      ->required();
  std::vector<std::string> methods;
  for (const MethodPreset& m : MethodPresets()) methods.push_back(m.name);
  methods.push_back("default");
  app.add_option("--method", args->method,
                 "reconstruction method (" + JoinMethodNames(methods) +
                     "); overrides as name:key=value[:key=value...], keys: " + MethodOverrideKeyList())
      ->capture_default_str();
  app.add_option("--mapping", args->mapping,
                 "none, or a keypoint mapping file (plcr mapping; models/mapping-<layout>.json) when the joints are "
                 "a detector's keypoints renamed")
      ->capture_default_str();
  app.add_option("--min-confidence", args->min_confidence, "joints below this confidence count as missing")
      ->capture_default_str();
  AddYesNoOption(app, "--warm-start", &args->warm_start,
                 "start each frame from its track's previous anchor and camera (as in video)");
  app.add_option("--threads", args->threads, "worker threads (0 = all cores)")->capture_default_str();
  app.add_option("--progress-interval", args->progress_interval,
                 "seconds between two progress lines when stderr is not a terminal (a log)")
      ->capture_default_str();
  AddYesNoOption(app, "--quiet,-q", &args->quiet, "no progress or summary on stderr");
  return [args] { return RunLift(*args); };
}

}  // namespace plcr
