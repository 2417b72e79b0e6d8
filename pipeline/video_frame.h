// The data that flows through plcr video's graph: a frame's job (its image,
// its people, their results) and the per-track state the stages carry from
// frame to frame. The stages (pipeline/video_stages.h) and the outputs
// (pipeline/video_outputs.h) read and fill these; video_pipeline.cc wires them.
#pragma once

#include "io/keypoints.h"
#include "reconstruct/body.h"
#include "reconstruct/reconstruct.h"
#include "reconstruct/track.h"
#include "reconstruct/world_trajectory.h"
#include "video/image.h"

#include <Eigen/Core>

#include <array>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace plcr {

// The path drawn on the panel's floor: the last 300 frames.
constexpr size_t kPathFrames = 300;

// One track's result in one frame.
struct TrackResult {
  int track = 0;
  bool ok = false;
  std::string status;
  JointPositions joints_in_view = JointPositions::Constant(std::numeric_limits<double>::quiet_NaN());
  double scale = 0;
  double reprojection_error = std::numeric_limits<double>::quiet_NaN();
  int anchor = -1;
  Observation observed;
  // What the reconstruction fitted (the observation moved by the keypoint
  // mapping), the bone scales that best explain it with this frame's pose.
  Observation fitted;
  BodyScales body = UnitBodyScales();
  double seconds = 0;
  // --frame world / camera: the pose (model frame, cm), where it is in the
  // camera, its joints there (metres, smoothed) and the waist's recent path on the floor.
  JointPositions joints_in_model = JointPositions::Constant(std::numeric_limits<double>::quiet_NaN());
  PoseInCamera pose_in_camera;
  JointPositions joints_in_camera = JointPositions::Constant(std::numeric_limits<double>::quiet_NaN());
  std::vector<Eigen::Vector2d> path_on_floor;
};

// Per track: the warm start (reconstruction, in frame order when used) and
// the smoothing (always in frame order); the two stages never share a field.
struct TrackState {
  // A new track's state, its filters set from the One Euro parameters (the
  // camera-frame ones on metres).
  explicit TrackState(const OneEuroParameters& one_euro = OneEuroParameters{});
  TrackWarmStart warm_start;
  JointsOneEuro filters;             // the joints in the view frame, cm
  JointsOneEuro camera_filters;      // the joints in the camera, metres
  std::deque<Eigen::Vector2d> path;  // the waist's recent (x, z) on the floor, cm
  double last_smoothed_time = -1e9;
  TrackBody body;  // the track's body: the running geometric mean of its frames' bone scales
};

struct FrameJob {
  int ordinal = 0;  // 0, 1, 2, ... in processing order (the sequencers' key)
  int frame = 0;    // frame index of the video / keypoints
  // Presentation time, seconds: the video frame's timestamp from the first
  // frame's (variable frame rates kept), or frame / fps without a video.
  double time_s = 0;
  Image image;
  std::vector<Detection> people;
  std::vector<TrackState*> states;  // people[k]'s track (owned by the run, alive while the job is)
  // A stream: the tracks finished before this frame (no detection from it
  // on), closed by the writer once it has written this frame.
  std::vector<int> retired;
  std::vector<TrackResult> results;
  // --frame world: the world frame once the floor is estimated (set by the
  // serial smooth stage, in frame order; empty for the frames before).
  std::optional<WorldFrame> world;
  Image rendered;
};
using JobPtr = std::shared_ptr<FrameJob>;

}  // namespace plcr
