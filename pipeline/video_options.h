// The options of one `plcr video` run (VideoOptions: what the CLI's flags
// set; docs/formats.md for the inputs, README for the outputs).
#pragma once

#include "io/keypoint_stream.h"
#include "io/keypoints.h"
#include "reconstruct/one_euro.h"
#include "tracking/tracking.h"
#include "pipeline/video_report.h"
#include "reconstruct/world_trajectory.h"
#include "util/cancel.h"
#include "video/render.h"
#include "video/video_io.h"

#include <string>

namespace plcr {

// The token RequestVideoStop() cancels (the default of VideoOptions::cancel).
CancelToken ProcessVideoStopToken();

struct VideoOptions {
  // OpenPose folder, COCO results JSON or long CSV; "-" = OpenPose JSON lines
  // on stdin as they arrive (docs/formats.md "Keypoint streams").
  std::string keypoints;
  KeypointFormat format = KeypointFormat::kAuto;
  // keypoints is an OpenPose folder still being written: new files are read
  // in frame order as they appear; the stream ends at the file END or after
  // stream.idle_timeout_seconds without a new file.
  bool follow = false;
  // A stream (stdin or --follow): the idle timeout, the longest line.
  KeypointStreamOptions stream;
  // A stream: > 0 = every frame waits for this many later frames, and a
  // detection whose track has fewer than tracking.min_track_frames
  // detections by then is dropped (an online --min-track-frames, at a latency
  // of this many frames); 0 = no dropping. Streams are never stitched.
  int stream_track_delay = 0;
  // A stream: at most this many tracks in all (0 = no cap; and at most
  // kMaxLiveTracks at once, util/limits.h): a person who would start a track
  // beyond it is dropped, counted in summary.json (tracking.capped_detections).
  // Each track is a BVH file and an entry of summary.json.
  int stream_max_tracks = 1000;
  // Stops the run after the frames in flight (outputs closed, summary.json
  // "interrupted"). By default the process-wide token of RequestVideoStop();
  // give a token of your own to stop one run only.
  CancelToken cancel = ProcessVideoStopToken();
  // Without a video: the size of the images the keypoints are in (0 x 0 = a
  // robust extent of the keypoints, files only; a stream needs it).
  int canvas_width = 0, canvas_height = 0;
  // "" = draw on a blank canvas sized to the keypoints (a robust extent, at
  // most kMaxCanvasWidth x kMaxCanvasHeight; the keypoint frames then span at
  // most kMaxFrameSpan: util/limits.h).
  std::string video;
  std::string out_dir;
  std::string model;  // "" = the bundled model
  std::string method = "default";
  // Detector keypoint offsets (io/mapping_file.h): "auto" = the bundled
  // mapping of the keypoints' layout (models/mapping-<layout>.json) if there
  // is one, "none", or a mapping file.
  std::string mapping = "auto";
  KeypointReadOptions read;
  TrackingOptions tracking;
  // Each frame starts from its track's previous anchor and camera (the
  // method's warm search, ReconstructOptions::warm_*: about half the PMP runs
  // of a cold frame, as accurate after smoothing: docs/results.md "Warm start
  // and smoothing, measured"). Frames are then reconstructed one at a time, a
  // frame's runs in parallel; false = every frame cold, frames in parallel.
  bool warm_start = true;
  // The frame of the CSV and BVH coordinates (pipeline/world_trajectory.h):
  // world (default: y up, metres, the floor at y = 0), camera, or view (cm, no depth).
  WorldOptions world;
  // One body per track: each frame's bone scales (reconstruct/body.h) fitted
  // to its 2D joints, their running mean over the track's frames so far, and
  // every output pose's bones set to the model's lengths times them (constant
  // bone lengths once the estimate settles; the reprojection error reported is then of these joints).
  // Off by default: it trades 2D fit for constant bones (docs/wide-prior.md, "One body per track").
  bool track_body = false;
  // One Euro filter on the 3D joints; defaults chosen by `plcr bench --mode sequence` (docs/results.md).
  bool smoothing = true;
  OneEuroParameters one_euro{3.0, 0.05, 1.0};
  bool write_video = true;  // false: --no-video
  // false: --no-bvh. Each track's BVH is streamed to a temporary beside it
  // as the frames come (BvhStreamWriter: memory flat in the video's length).
  bool write_bvh = true;
  // An OpenSim TRC marker file per track (io/trc_writer.h): the BVH's joints
  // as 18 markers, mm, y up, streamed the same way. --export trc.
  bool write_trc = false;
  // A binary glTF 2.0 file per track (io/gltf_writer.h): the BVH's rig as an
  // animated, skinned armature, metres, y up, streamed the same way. --export glb.
  bool write_glb = false;
  double fps = 0;  // without a video: the keypoints' frame rate (0 = 25)
  EncoderOptions encoder;
  OverlayOptions overlay;
  bool csv_wide = false;  // one row per frame and track instead of per joint
  // report.html (pipeline/video_report.h): the run's page, every frame's
  // joints kept in memory until the end for it (about 250 bytes per track
  // and frame). --report.
  ReportOptions report;
  int max_frames_in_flight = 8;
  int threads = 0;
  bool Check(std::string* error) const;
};

}  // namespace plcr
