// What a `plcr video` run did, as plain data: the counts, the tracks, the
// values the run actually used (format, layout, mapping, focal length, the
// floor, threads), the outputs written, notes and warnings. ToJson() is
// summary.json (docs/formats.md "summary.json").
#pragma once

#include "io/keypoint_stream.h"
#include "io/keypoints.h"
#include "tracking/tracking.h"
#include "pipeline/video_options.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace plcr {

struct TrackSummary {
  int frames = 0;
  int failed_frames = 0;
  double mean_reprojection_error = 0;  // pixels, over the reconstructed frames (NaN: none)
  int first_frame = 0, last_frame = 0;
};

// --frame world / camera: where the camera's focal length came from and, in
// the world frame, the floor found.
struct CoordinatesSummary {
  double focal_px = 0;
  std::string
      focal_from;  // OptionName("world.focal_px"), OptionName("world.fov_deg") + " 60", "the video's metadata: ..."
  int ground_poses = 0;  // the poses the floor was estimated from (--frame world with the ground)
  std::optional<double> camera_height_m;
  std::optional<Eigen::Vector3d> up_in_camera;  // the world's y axis in camera coordinates
};

// A keypoint stream's reading (stdin or --follow).
struct StreamSummary {
  std::string source;
  KeypointStreamStats stats;
  std::string ended_by;  // idle_timeout, sentinel, folder_removed, interrupted, end_of_input
};

struct VideoSummary {
  bool interrupted = false;  // stopped by RequestVideoStop() (SIGINT/SIGTERM in the CLI)
  std::string error;         // "" or the errors that failed the run, the first first ("; also ...")
  int frames = 0;            // frames processed (video frames, or keypoint frame indices)
  int keypoint_frames = 0;
  int detections = 0;
  int video_frames = 0;
  int frames_without_keypoints = 0;      // video frames beyond the keypoints or with no entry
  int keypoint_frames_beyond_video = 0;  // keypoint frames past the video's last frame (ignored)
  int confidences_clamped = 0;           // confidences above 1 in a file, clamped (skeleton/keypoints_2d.h)
  bool video_truncated = false;          // the video ended early (a cut file)
  std::string video_ended_by;            // with a video: interrupted, idle_timeout, truncated, end_of_input
  std::map<int, TrackSummary> tracks;
  TrackingSummary tracking;
  // The inputs as read: format and layout, tracked in the file, their extent
  // against the picture, the picture's size, rotation and rate.
  KeypointFormat format = KeypointFormat::kOpenPose;
  KeypointLayout layout = KeypointLayout::kBody25;
  bool streaming = false;
  std::optional<StreamSummary> stream;
  bool tracked_in_file = false;
  bool keypoints_outside_frame = false;
  double fps = 0;
  int width = 0, height = 0;
  int rotation_degrees = 0;
  int threads = 0;  // the task arena's slots
  double read_seconds = 0, total_seconds = 0;
  double reconstruct_seconds = 0;  // summed over frames (all tracks)
  std::string model_path;
  std::string model_id;
  std::string mapping_path;  // the keypoint mapping used ("" = none)
  CoordinatesSummary coordinates;
  std::vector<std::string> outputs;  // the files written (and only those), in --out
  std::vector<std::string> notes;    // outputs not written and why ("no frames, so no overlay.mp4")
  // Mismatches between the inputs, and what the video decoder met, one line
  // each (the CLI prints them on stderr): keypoint frames beyond the video, a
  // video cut short or of one frame, keypoints outside the picture, a change
  // of resolution, decoder errors.
  std::vector<std::string> warnings;
  nlohmann::json fingerprint;  // pipeline/fingerprint.h VideoFingerprint: what plcr batch compares to resume

  // summary.json: this summary with the options of the run (no -0.0: a value
  // whose sign is rounding noise is 0).
  nlohmann::json ToJson(const VideoOptions& options) const;
};

}  // namespace plcr
