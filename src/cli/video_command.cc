// plcr video: the main job (README "Video").
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/progress.h"
#include "pipeline/video_pipeline.h"
#include "util/error.h"
#include "util/limits.h"

#include <fmt/format.h>

#include <csignal>
#include <cstdio>
#include <memory>
#include <unistd.h>

namespace plcr {
namespace {

extern "C" void OnStopSignal(int) { RequestVideoStop(); }

struct VideoArgs {
  VideoOptions options;
  std::string format = "auto";
  std::string csv_layout = "long";
  bool no_video = false;
  bool no_bvh = false;
  std::string canvas;
  bool cold = false;
  std::string frame = "world";
  std::string panel = "inset";
  bool quiet = false;
  double progress_interval = 5;
};

int RunVideo(VideoArgs args) {
  VideoOptions& o = args.options;
  const std::optional<KeypointFormat> format = KeypointFormatFromName(args.format);
  if (!format) throw OptionError("--format", "expected auto, openpose, coco or csv, got '" + args.format + "'");
  o.format = *format;
  if (args.csv_layout != "long" && args.csv_layout != "wide")
    throw OptionError("--csv-layout", "expected long or wide, got '" + args.csv_layout + "'");
  o.csv_wide = args.csv_layout == "wide";
  o.write_video = !args.no_video;
  o.write_bvh = !args.no_bvh;
  if (!args.canvas.empty()) {
    char x = 0;
    int consumed = 0;
    if (std::sscanf(args.canvas.c_str(), "%d%c%d%n", &o.canvas_width, &x, &o.canvas_height, &consumed) != 3 ||
        x != 'x' || consumed != static_cast<int>(args.canvas.size()))
      throw OptionError("--canvas", "expected WxH (e.g. 1920x1080), got '" + args.canvas + "'");
  }
  if (args.cold) o.warm_start = false;
  const std::optional<OutputFrame> frame = OutputFrameFromName(args.frame);
  if (!frame) throw OptionError("--frame", "expected world, camera or view, got '" + args.frame + "'");
  o.world.frame = *frame;
  const std::optional<OverlayPanel> panel = OverlayPanelFromName(args.panel);
  if (!panel) throw OptionError("--panel", "expected inset or side, got '" + args.panel + "'");
  o.overlay.panel = *panel;
  std::string why;
  if (!o.Check(&why)) throw OptionError("video", why);
  if (!(args.progress_interval > 0 && args.progress_interval <= 3600))
    throw OptionError("--progress-interval", fmt::format("must be in (0, 3600] seconds, got {}", args.progress_interval));
  ProgressLine line("video", "frames", args.quiet, args.progress_interval);
  const VideoProgress progress = [&line](int done, int total, double) { line.Update(done, total); };
  // SIGINT / SIGTERM: finish the frames in flight, close the outputs, exit 5.
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const VideoSummary s = RunVideoPipeline(o, progress);
  line.Finish();
  // Mismatches are printed even with --quiet: the outputs are complete, but perhaps not what was meant.
  for (const std::string& w : s.warnings) std::fprintf(stderr, "plcr: warning: %s\n", w.c_str());
  if (!args.quiet) {
    int failed = 0;
    for (const auto& [track, ts] : s.tracks) failed += ts.failed_frames;
    std::fprintf(stderr, "video: %d frames (%dx%d, %.2f fps), %zu tracks, %d failed frames, %.1f s (%.1f frames/s)\n",
                 s.frames, s.width, s.height, s.fps, s.tracks.size(), failed, s.total_seconds,
                 s.frames / std::max(s.total_seconds, 1e-9));
  }
  std::printf("wrote %s:", o.out_dir.c_str());
  int bvh = 0;
  for (const std::string& f : s.outputs) {
    if (f.rfind("track_", 0) == 0) {
      ++bvh;
      continue;
    }
    std::printf(" %s", f.c_str());
  }
  if (bvh == 1) std::printf(" track_%d.bvh", s.tracks.begin()->first);
  else if (bvh > 1) std::printf(" and %d track_<id>.bvh", bvh);
  for (const std::string& note : s.notes) std::printf(" (%s)", note.c_str());
  std::printf("%s\n", s.interrupted ? " (interrupted: complete up to the last frame written)" : "");
  std::fflush(stdout);
  return s.interrupted ? kExitInterrupted : kExitOk;
}

}  // namespace

CommandRunner AddVideoCommand(CLI::App& app) {
  auto args = std::make_shared<VideoArgs>();
  VideoOptions& o = args->options;
  app.add_option("--keypoints,-k", o.keypoints,
                 fmt::format("2D keypoints: an OpenPose JSON folder, a COCO results JSON (AlphaPose, MMPose) or the "
                             "long CSV of plcr lift; frame numbers 0 to {}, each file at most {} MiB; - = a stream on "
                             "stdin, one OpenPose frame object per line (docs/formats.md), tracked online: no "
                             "stitching, no --min-track-frames unless --stream-track-delay",
                             kMaxFrameNumber, kMaxKeypointFileBytes >> 20))
      ->required();
  app.add_flag("--follow", o.follow,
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
  app.add_flag("--no-bvh", args->no_bvh,
               "skip track_<id>.bvh (their frames are kept in memory to the end: for a long stream)");
  app.add_flag("--fragmented-mp4", o.encoder.fragmented,
               "overlay.mp4 as a fragmented MP4 that plays while it is written (its .part-<pid> file)");
  app.add_option("--video", o.video,
                 fmt::format("the video the keypoints belong to: a file, - (stdin) or a URL FFmpeg opens, read "
                             "forward only (give --fps when the stream has no rate) (else a blank canvas sized to the keypoints, outliers "
                             "clipped, at most {}x{}; the keypoint frames then span at most {} frames)",
                             kMaxCanvasWidth, kMaxCanvasHeight, kMaxFrameSpan));
  app.add_option("--out,-o", o.out_dir,
                 "output folder (overlay.mp4, trajectories.csv, track_<id>.bvh, summary.json), locked while the run "
                 "lasts (.plcr.lock: a second run on it fails at once); reused, the files of those names (and "
                 "leftover temporaries) are removed at the start, other files are kept; an input there under an "
                 "output's name is refused")
      ->required();
  app.add_option("--model", o.model, "model file or bundled model name (default, wide-research; default: default)");
  app.add_option("--format", args->format, "keypoint format: auto, openpose, coco, csv")->capture_default_str();
  app.add_option("--method", o.method, "reconstruction method (see plcr lift --help)")->capture_default_str();
  app.add_option("--mapping", o.mapping,
                 "detector keypoint offsets: auto (the bundled mapping of the keypoints' layout, "
                 "models/mapping-<layout>.json, if any), none, or a file made by plcr mapping")
      ->capture_default_str();
  app.add_option("--min-confidence", o.read.min_confidence, "joints below this confidence count as missing")->capture_default_str();
  app.add_flag("--no-video", args->no_video, "skip overlay.mp4");
  app.add_flag("--warm-start", o.warm_start,
               "start each frame from its track's previous anchor and camera (the default): about half the PMP runs "
               "of a cold frame, as accurate after smoothing; frames one at a time, a frame's runs in parallel "
               "(--warm-start=false or --cold: off)");
  app.add_flag("--cold", args->cold, "every frame from scratch, frames in parallel (overrides --warm-start)");
  app.add_option("--frame", args->frame,
                 "coordinates of the CSV and BVH: world (y up, metres, the floor at y = 0, the origin below the camera), "
                 "camera (x right, y down, z forward, metres) or view (cm, image-centred, no depth: before 2026-12-16)")
      ->capture_default_str();
  CLI::Option* focal =
      app.add_option("--focal-px", o.world.focal_px,
                     "the camera's focal length, pixels (0 = the video file's 35 mm-equivalent focal length when its "
                     "metadata has one, as phones write it, else --fov-deg)")
          ->capture_default_str();
  CLI::Option* fov = app.add_option("--fov-deg", o.world.fov_deg,
                                    "the camera's horizontal field of view when --focal-px is 0 and the video's "
                                    "metadata has no focal length (given, it comes before the metadata), degrees "
                                    "(65: about a phone's main camera)")
                         ->capture_default_str();
  app.add_option("--perspective", o.world.perspective,
                 "world/camera: refine each pose's rotation and position with a pinhole camera of that focal length")
      ->capture_default_str();
  app.add_option("--ground", o.world.ground,
                 "world: estimate the floor from the feet (false: y up along the camera's -y, the origin at the camera)")
      ->capture_default_str();
  app.add_option("--ground-frames", o.world.ground_frames,
                 "world: poses the floor is estimated from; the CSV rows wait for them (a stream's first rows too)")
      ->capture_default_str();
  app.add_option("--smooth", o.smoothing, "One Euro filter on the 3D joints")->capture_default_str();
  app.add_option("--track-body", o.track_body,
                 "one body per track: constant bone lengths, from the track's frames so far (running mean of fitted "
                 "bone scales); for animation, at a cost in 2D fit (docs/wide-prior.md)")
      ->capture_default_str();
  app.add_option("--one-euro-min-cutoff", o.one_euro.min_cutoff, "One Euro: cutoff at rest, Hz")->capture_default_str();
  app.add_option("--one-euro-beta", o.one_euro.beta, "One Euro: speed coefficient")->capture_default_str();
  app.add_option("--fps", o.fps, "frame rate, 1/3600 to 1000 (0 = the video's, or 25 without one or when the stream has none)")
      ->capture_default_str();
  app.add_option("--crf", o.encoder.crf, "x264 CRF of overlay.mp4")->capture_default_str();
  app.add_option("--preset", o.encoder.preset, "x264 preset of overlay.mp4")->capture_default_str();
  app.add_option("--panel", args->panel, "3D panel: inset (over the frame's corner) or side (beside it)")->capture_default_str();
  app.add_option("--panel-scale", o.overlay.panel_scale, "3D panel size relative to the default, 1 to 3")->capture_default_str();
  app.add_option("--csv-layout", args->csv_layout, "trajectories.csv: long (a row per joint) or wide (a row per frame and track)")
      ->capture_default_str();
  app.add_option("--max-frames-in-flight", o.max_frames_in_flight, "frames decoded ahead at most")->capture_default_str();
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
  app.add_flag("--quiet,-q", args->quiet, "no progress or summary on stderr (warnings are still printed)");
  return [args, focal, fov] {
    args->options.world.focal_from_metadata = focal->count() == 0 && fov->count() == 0;
    return RunVideo(*args);
  };
}

}  // namespace plcr
