// plcr video: the main job (README "Video").
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/keypoint_options.h"
#include "cli/progress.h"
#include "pipeline/video_pipeline.h"
#include "util/error.h"
#include "util/limits.h"
#include "util/file.h"
#include "util/text.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>
#include <utility>
#include <vector>
#include <unistd.h>

namespace plcr {
namespace {

// The first SIGINT / SIGTERM stops the run after the frames in flight; a
// second one (half a second later or more) ends the process at once (ForceStopWatch).
std::atomic<int> g_stop_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler adds to it");
extern "C" void OnStopSignal(int) {
  if (g_stop_signals.fetch_add(1, std::memory_order_relaxed) == 0) RequestVideoStop();
}

// While a run lasts, watches for a second stop signal (frames in flight may
// take long: 300 people a frame): then removes this process's temporaries
// (util/file.h RemoveTemporaryFilesAndExit: .part-<pid>, .tmp-<pid>; no
// writer can make one after) and exits 130 at once. A thread, not the
// handler, so it may take a lock and remove files.
class ForceStopWatch {
 public:
  explicit ForceStopWatch(std::string out_dir) : out_dir_(std::move(out_dir)), thread_([this] { Watch(); }) {}
  ~ForceStopWatch() {
    done_.store(true);
    thread_.join();
  }

 private:
  void Watch() {
    // Signals within kSameStop of the first are that stop again (scancel
    // signals the whole job while plcr batch forwards its own SIGTERM).
    constexpr auto kSameStop = std::chrono::milliseconds(500);
    int stops_seen = 0;
    std::chrono::steady_clock::time_point first_seen;
    while (!done_.load()) {
      const int signals = g_stop_signals.load(std::memory_order_relaxed);
      if (signals > 0 && stops_seen == 0) {
        first_seen = std::chrono::steady_clock::now();
        stops_seen = signals;
      } else if (signals > stops_seen && std::chrono::steady_clock::now() - first_seen < kSameStop) {
        stops_seen = signals;
      }
      if (stops_seen > 0 && signals > stops_seen)
        RemoveTemporaryFilesAndExit(128 + SIGINT, "plcr: video: stopped at once by a second signal: the outputs in " +
                                                      out_dir_ + " are not written");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  std::string out_dir_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

struct VideoArgs {
  VideoOptions options;
  std::string format = "auto";
  KeypointReadArgs keypoint_read;  // --keypoint-layout, --image-size
  std::string csv_layout = "long";
  bool no_video = false;
  bool no_bvh = false;
  std::string exports = "bvh";
  std::string canvas;
  std::string frame = "world";
  std::string panel = "inset";
  bool quiet = false;
  double progress_interval = 5;
};

// The VideoOptions of the parsed arguments (names to enums, --canvas),
// checked as a run checks them: throws OptionError naming the option.
void ResolveVideoArgs(VideoArgs& args) {
  VideoOptions& o = args.options;
  // --format, --csv-layout, --frame and --panel are names the parser checked (IsMember).
  o.format = KeypointFormatFromName(args.format).value();
  ResolveKeypointReadArgs(args.keypoint_read, &o.read);
  o.csv_wide = args.csv_layout == "wide";
  o.write_video = !args.no_video;
  // --export: a comma-separated list of per-track files (--no-bvh takes bvh out of it).
  o.write_bvh = o.write_trc = o.write_glb = false;
  for (size_t start = 0; start <= args.exports.size();) {
    const size_t comma = std::min(args.exports.find(',', start), args.exports.size());
    const std::string item = args.exports.substr(start, comma - start);
    if (item == "bvh")
      o.write_bvh = true;
    else if (item == "trc")
      o.write_trc = true;
    else if (item == "glb")
      o.write_glb = true;
    else if (!item.empty() || args.exports.empty())
      throw OptionError(
          "--export", "expected a comma-separated list of bvh, trc and glb (e.g. bvh,glb), got '" + args.exports + "'");
    start = comma + 1;
  }
  if (args.no_bvh) o.write_bvh = false;
  if (!args.canvas.empty()) {
    char x = 0;
    int consumed = 0;
    if (std::sscanf(args.canvas.c_str(), "%d%c%d%n", &o.canvas_width, &x, &o.canvas_height, &consumed) != 3 ||
        x != 'x' || consumed != static_cast<int>(args.canvas.size()))
      throw OptionError("--canvas", "expected WxH (e.g. 1920x1080), got '" + args.canvas + "'");
    // 0x0 is the options' "not given" (the keypoints' extent): given, a size is at least 1x1.
    if (o.canvas_width < 1 || o.canvas_height < 1)
      throw OptionError("--canvas", fmt::format("must be WxH with 1 <= W <= {} and 1 <= H <= {}, got '{}'",
                                                kMaxCanvasWidth, kMaxCanvasHeight, args.canvas));
  }
  if (args.keypoint_read.image_size.empty() && o.canvas_width > 0) {
    // The canvas is the size of the images the keypoints are in.
    o.read.image_width = o.canvas_width;
    o.read.image_height = o.canvas_height;
  }
  o.world.frame = OutputFrameFromName(args.frame).value();
  o.overlay.panel = OverlayPanelFromName(args.panel).value();
  std::string why;
  if (!o.Check(&why)) throw OptionError("video", why);
  if (!(args.progress_interval > 0 && args.progress_interval <= 3600))
    throw OptionError("--progress-interval",
                      fmt::format("must be in (0, 3600] seconds, got {}", args.progress_interval));
}

int RunVideo(VideoArgs args) {
  ResolveVideoArgs(args);
  const VideoOptions& o = args.options;
  ProgressLine line("video", "frames", args.quiet, args.progress_interval);
  const VideoProgress progress = [&line](int done, int total, double) { line.Update(done, total); };
  // SIGINT / SIGTERM: finish the frames in flight, close the outputs, exit 5.
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::optional<ForceStopWatch> watch(std::in_place, o.out_dir);
  const VideoSummary s = RunVideoPipeline(o, progress);
  watch.reset();
  line.Finish();
  // Mismatches are printed even with --quiet: the outputs are complete, but perhaps not what was meant.
  for (const std::string& w : s.warnings) PrintWarning(w);
  if (!args.quiet) {
    int failed = 0;
    for (const auto& [track, ts] : s.tracks) failed += ts.failed_frames;
    std::fprintf(stderr, "video: %s (%dx%d, %.2f fps), %s, %s, %.1f s (%.1f frames/s)\n",
                 Plural(s.frames, "frame").c_str(), s.width, s.height, s.fps,
                 Plural(static_cast<int64_t>(s.tracks.size()), "track").c_str(), Plural(failed, "failed frame").c_str(),
                 s.total_seconds, s.frames / std::max(s.total_seconds, 1e-9));
  }
  std::printf("wrote %s:", o.out_dir.c_str());
  // The per-track files by kind (.bvh, .trc, .glb): one is named, more are counted.
  std::vector<std::pair<std::string, std::vector<std::string>>> per_track;
  for (const std::string& f : s.outputs) {
    if (f.rfind("track_", 0) != 0) {
      std::printf(" %s", f.c_str());
      continue;
    }
    const std::string ext = f.substr(f.rfind('.'));
    auto kind = std::find_if(per_track.begin(), per_track.end(), [&](const auto& k) { return k.first == ext; });
    if (kind == per_track.end()) kind = per_track.insert(per_track.end(), {ext, {}});
    kind->second.push_back(f);
  }
  for (const auto& [ext, names] : per_track) {
    if (names.size() == 1)
      std::printf(" %s", names[0].c_str());
    else
      std::printf(" and %zu track_<id>%s", names.size(), ext.c_str());
  }
  for (const std::string& note : s.notes) std::printf(" (%s)", note.c_str());
  std::printf("%s\n", s.interrupted ? " (interrupted: complete up to the last frame written)" : "");
  std::fflush(stdout);
  return s.interrupted ? kExitInterrupted : kExitOk;
}

}  // namespace

namespace {

// The options of plcr video on app, into *args; focal and fov say whether
// --focal-px / --fov-deg were given (the focal length from the video's metadata otherwise).
struct VideoCommandLine {
  std::shared_ptr<VideoArgs> args;
  CLI::Option* focal = nullptr;
  CLI::Option* fov = nullptr;
  void Parsed() const { args->options.world.focal_from_metadata = focal->count() == 0 && fov->count() == 0; }
};

// --format, --keypoint-layout, --image-size: how the keypoint file is read.
void AddKeypointFormatOptions(CLI::App& app, VideoArgs& args) {
  app.add_option("--format", args.format,
                 "keypoint format: " + KeypointFormatNames() +
                     " (auto: by the file name, structure and number of keypoints; docs/formats.md)")
      ->check(CLI::IsMember(NameList(KeypointFormatNames())))
      ->capture_default_str();
  AddKeypointReadOptions(app, args.keypoint_read, "--canvas, else the --video's frame size, also from a pipe");
}

// The keypoints, the stream, the video, --out, the model, method and mapping.
void AddVideoInputOptions(CLI::App& app, VideoArgs& a) {
  VideoArgs* args = &a;
  VideoOptions& o = a.options;
  app.add_option("--keypoints,-k", o.keypoints,
                 fmt::format("2D keypoints: an OpenPose JSON folder (BODY_25, COCO-18, HALPE_26), a COCO results "
                             "JSON (AlphaPose, MMPose), MMPose inferencer JSON, MediaPipe Pose landmarks, YOLO pose "
                             "labels (docs/formats.md) or the long CSV of plcr lift; frame numbers 0 to {}, each file "
                             "at most {} MiB; - = a stream on "
                             "stdin, one OpenPose frame object per line (docs/formats.md), tracked online: no "
                             "stitching, no --min-track-frames unless --stream-track-delay",
                             kMaxFrameNumber, kMaxKeypointFileBytes >> 20))
      ->required();
  AddYesNoOption(app, "--follow", &o.follow,
                 "--keypoints is an OpenPose folder still being written: files are read in frame order as they "
                 "appear, tracked online (as for -); ends at a file named END or after --idle-timeout");
  app.add_option("--idle-timeout", o.stream.idle_timeout_seconds,
                 "a stream (- or --follow) ends after this many seconds without new keypoints, a --video pipe or URL "
                 "after this many without data (the frames so far kept, a warning); --follow waits this long for "
                 "its folder to be made (0 = wait for ever); said in summary.json")
      ->capture_default_str();
  app.add_option("--max-tracks", o.stream_max_tracks,
                 fmt::format("a stream: at most this many tracks (BVH files) in all, and {} at once; a person who "
                             "would start one more is dropped, counted in summary.json (0 = no cap)",
                             kMaxLiveTracks))
      ->capture_default_str();
  app.add_option("--stream-track-delay", o.stream_track_delay,
                 "a stream: hold each frame until this many later frames have come and drop the detections of "
                 "tracks with fewer than --min-track-frames detections by then (latency: this many frames; 0 = keep "
                 "every track; streams are never stitched)")
      ->capture_default_str();
  app.add_option("--canvas", args->canvas,
                 "WxH: without --video, the size of the images the keypoints are in (needed for a stream; a file's "
                 "default is the keypoints' extent)");
  AddYesNoOption(app, "--no-bvh", &args->no_bvh, "skip track_<id>.bvh (whatever --export says)");
  app.add_option("--export", args->exports,
                 "per-track files, comma-separated: bvh (track_<id>.bvh, an animated skeleton), trc "
                 "(track_<id>.trc, the 18 joints as OpenSim markers, mm, y up) and glb (track_<id>.glb, the BVH's "
                 "skeleton as an animated glTF 2.0 armature for Blender and web viewers, m, y up)")
      ->capture_default_str();
  AddYesNoOption(app, "--fragmented-mp4", &o.encoder.fragmented,
                 "overlay.mp4 as a fragmented MP4 that plays while it is written (its .part-<pid> file)");
  app.add_option(
      "--video", o.video,
      fmt::format(
          "the video the keypoints belong to: a file, - (stdin) or a URL FFmpeg opens, read "
          "forward only (give --fps when the stream has no rate) (else a blank canvas sized to the keypoints, outliers "
          "clipped, at most {}x{}; the keypoint frames then span at most {} frames)",
          kMaxCanvasWidth, kMaxCanvasHeight, kMaxFrameSpan));
  app.add_option("--out,-o", o.out_dir,
                 "output folder (overlay.mp4, trajectories.csv, track_<id>.bvh, summary.json; with --report "
                 "report.html), locked while the run lasts (.plcr.lock: a second run on it fails at once); reused, "
                 "the files of those names (and leftover temporaries) are removed at the start, other files are "
                 "kept; an input there under an output's name is refused")
      ->required();
  AddModelOption(app, &o.model);
  AddKeypointFormatOptions(app, *args);
  app.add_option("--method", o.method, "reconstruction method (see plcr lift --help)")->capture_default_str();
  app.add_option("--mapping", o.mapping,
                 "detector keypoint offsets: auto (the bundled mapping of the keypoints' layout, "
                 "models/mapping-<layout>.json, if any), none, or a file made by plcr mapping")
      ->capture_default_str();
  app.add_option("--min-confidence", o.read.min_confidence, "joints below this confidence count as missing")
      ->capture_default_str();
}

// --no-video, the warm start, the output frame and the camera's focal length.
std::pair<CLI::Option*, CLI::Option*> AddVideoFrameOptions(CLI::App& app, VideoArgs& a) {
  VideoArgs* args = &a;
  VideoOptions& o = a.options;
  AddYesNoOption(app, "--no-video", &args->no_video, "skip overlay.mp4");
  AddYesNoOption(app, "--report", &o.report.write,
                 "also write report.html: one offline page with the run's headline, per track the reprojection "
                 "error, confidence and joint heights over time, the path on the floor, and a 3D view of the "
                 "skeletons with a frame slider that follows overlay.mp4 (keeps every frame's joints in memory)");
  app.add_option("--report-plot-points", o.report.max_plot_points,
                 "report.html: the most points a line of its time plots draws (a long clip's frames in buckets); "
                 "the 3D view has every frame")
      ->capture_default_str();
  AddYesNoOption(app, "--warm-start", &o.warm_start,
                 "start each frame from its track's previous anchor and camera: about half the PMP runs of a cold "
                 "frame, as accurate after smoothing; frames one at a time, a frame's runs in parallel "
                 "(--no-warm-start: every frame from scratch, frames in parallel)");
  app.add_option(
         "--frame", args->frame,
         "coordinates of the CSV and BVH: world (y up, metres, the floor at y = 0, the origin below the camera), "
         "camera (x right, y down, z forward, metres) or view (cm, image-centred, no depth: before 2026-12-16)")
      ->check(CLI::IsMember({OutputFrameName(OutputFrame::kWorld), OutputFrameName(OutputFrame::kCamera),
                             OutputFrameName(OutputFrame::kView)}))
      ->capture_default_str();
  CLI::Option* focal =
      app.add_option("--focal-px", o.world.focal_px,
                     fmt::format("the camera's focal length, pixels, {:g} to {:g} (0 = the video file's 35 "
                                 "mm-equivalent focal length when its metadata has one, as phones write it, else "
                                 "--fov-deg)",
                                 WorldOptions::kMinFocalPx, WorldOptions::kMaxFocalPx))
          ->capture_default_str();
  CLI::Option* fov = app.add_option("--fov-deg", o.world.fov_deg,
                                    "the camera's horizontal field of view when --focal-px is 0 and the video's "
                                    "metadata has no focal length (given, it comes before the metadata), degrees "
                                    "(65: about a phone's main camera)")
                         ->capture_default_str();
  AddYesNoOption(app, "--perspective", &o.world.perspective,
                 "world/camera: refine each pose's rotation and position with a pinhole camera of that focal length");
  AddYesNoOption(app, "--ground", &o.world.ground,
                 "world: estimate the floor from the feet (--no-ground: y up along the camera's -y, the origin at "
                 "the camera)");
  app.add_option("--ground-frames", o.world.ground_frames,
                 "world: poses the floor is estimated from; the CSV rows wait for them (a stream's first rows too)")
      ->capture_default_str();
  return {focal, fov};
}

// Smoothing, one body, the encoder and panel, the CSV layout, tracking, threads, progress.
void AddVideoRunOptions(CLI::App& app, VideoArgs& a) {
  VideoArgs* args = &a;
  VideoOptions& o = a.options;
  AddYesNoOption(app, "--smooth", &o.smoothing, "One Euro filter on the 3D joints");
  AddYesNoOption(app, "--track-body", &o.track_body,
                 "one body per track: constant bone lengths, from the track's frames so far (running mean of fitted "
                 "bone scales); for animation, at a cost in 2D fit (docs/wide-prior.md)");
  app.add_option("--one-euro-min-cutoff", o.one_euro.min_cutoff, "One Euro: cutoff at rest, Hz")->capture_default_str();
  app.add_option("--one-euro-beta", o.one_euro.beta, "One Euro: speed coefficient")->capture_default_str();
  app.add_option("--fps", o.fps,
                 "frame rate, 1/3600 to 1000 (0 = the video's, or 25 without one or when the stream has none)")
      ->capture_default_str();
  app.add_option("--crf", o.encoder.crf, "x264 CRF of overlay.mp4")->capture_default_str();
  app.add_option("--preset", o.encoder.preset, "x264 preset of overlay.mp4")->capture_default_str();
  app.add_option("--panel", args->panel, "3D panel: inset (over the frame's corner) or side (beside it)")
      ->check(CLI::IsMember({OverlayPanelName(OverlayPanel::kInset), OverlayPanelName(OverlayPanel::kSide)}))
      ->capture_default_str();
  app.add_option("--panel-scale", o.overlay.panel_scale, "3D panel size relative to the default, 1 to 3")
      ->capture_default_str();
  app.add_option("--csv-layout", args->csv_layout,
                 "trajectories.csv: long (a row per joint) or wide (a row per frame and track)")
      ->check(CLI::IsMember({"long", "wide"}))
      ->capture_default_str();
  app.add_option("--max-frames-in-flight", o.max_frames_in_flight, "frames decoded ahead at most")
      ->capture_default_str();
  app.add_option("--track-max-gap", o.tracking.max_gap, "frames a track survives unseen")->capture_default_str();
  app.add_option("--track-stitch-gap", o.tracking.stitch_max_gap,
                 "a track that ends is continued by one starting at most this many frames later where the two "
                 "match (a file: after tracking; a stream: as the new one starts; 0 = no stitching; untracked input "
                 "only)")
      ->capture_default_str();
  app.add_option("--min-track-frames", o.tracking.min_track_frames,
                 "tracks with fewer detections are dropped (at most the number of keypoint frames; untracked input "
                 "only; counted in summary.json)")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "threads: reconstruction, video decoder and x264 each (0 = all cores)")
      ->capture_default_str();
  app.add_option("--progress-interval", args->progress_interval,
                 "seconds between two progress lines when stderr is not a terminal (a log)")
      ->capture_default_str();
  AddYesNoOption(app, "--quiet,-q", &args->quiet, "no progress or summary on stderr (warnings are still printed)");
}

VideoCommandLine AddVideoOptions(CLI::App& app) {
  auto args = std::make_shared<VideoArgs>();
  AddVideoInputOptions(app, *args);
  const auto [focal, fov] = AddVideoFrameOptions(app, *args);
  AddVideoRunOptions(app, *args);
  return {args, focal, fov};
}

}  // namespace

CommandRunner AddVideoCommand(CLI::App& app) {
  const VideoCommandLine line = AddVideoOptions(app);
  return [line] {
    line.Parsed();
    return RunVideo(*line.args);
  };
}

std::string ParseVideoCommandLine(const std::vector<std::string>& arguments, VideoOptions* options) {
  CLI::App app;
  const VideoCommandLine line = AddVideoOptions(app);
  // The old spellings as plcr video takes them (its warnings are in the clip's log).
  const std::vector<std::string> rewritten = RewriteOldSpellings("video", arguments).arguments;
  std::vector<std::string> reversed(rewritten.rbegin(), rewritten.rend());  // CLI11 parses from the back
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    return "--help is not a plcr video option of a clip";
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  try {
    line.Parsed();
    ResolveVideoArgs(*line.args);
  } catch (const InputError& e) {
    return e.what();
  }
  *options = line.args->options;
  return "";
}

std::string CheckVideoCommandLine(const std::vector<std::string>& arguments) {
  VideoOptions options;
  return ParseVideoCommandLine(arguments, &options);
}

}  // namespace plcr
