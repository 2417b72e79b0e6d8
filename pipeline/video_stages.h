// The bodies of plcr video's graph nodes, one functor per stage, each on a
// FrameJob (pipeline/video_frame.h):
//   ReconstructStage (frames in parallel, or in frame order with the warm
//   start; a frame's tracks in parallel) -> SmoothStage (in frame order: one
//   body per track, the joints in the camera, One Euro, the world frame by
//   WorldPlacement) -> RenderStage (in parallel: the overlay frame).
// They hold references to what the run owns; tbb::flow copies node bodies,
// so the graph calls them through lambdas that capture them by reference.
#pragma once

#include "pipeline/video_frame.h"
#include "reconstruct/camera_space.h"
#include "reconstruct/reconstruct.h"
#include "reconstruct/track.h"
#include "reconstruct/world_trajectory.h"
#include "video/render.h"

#include <Eigen/Core>

#include <array>
#include <optional>

namespace plcr {

// What the stages need to know of the run: the picture and the options
// that change what they compute.
struct FrameStageSettings {
  Eigen::Vector2d image_centre = Eigen::Vector2d::Zero();  // pixels
  PinholeIntrinsics intrinsics;                            // --frame world / camera
  WorldOptions world;
  bool warm_start = true;
  bool track_body = false;
  bool smoothing = true;
};

// Reconstructs every person of a job (ReconstructResult -> TrackResult), the
// warm start from each track's state when settings.warm_start. The
// ReconstructOptions are read at each call (a stream's keypoint mapping is
// set once its layout is known, before its first person is reconstructed).
class ReconstructStage {
 public:
  ReconstructStage(const ReconstructionModel& model, const ReconstructOptions& options,
                   const FrameStageSettings& settings)
      : model_(model), options_(options), settings_(settings) {}
  JobPtr operator()(JobPtr job) const;
  // One person of the job: results[k] from people[k].
  void ReconstructTrack(FrameJob& job, size_t k) const;

 private:
  const ReconstructionModel& model_;
  const ReconstructOptions& options_;
  const FrameStageSettings& settings_;
};

// --frame world (serial, in frame order): the floor from the first
// world.ground_frames poses (or a level camera without --ground), then the
// job's world frame and each track's recent path on the floor.
class WorldPlacement {
 public:
  explicit WorldPlacement(const WorldOptions& world);
  void Place(FrameJob* job);
  // The world frame once known.
  const std::optional<WorldFrame>& world() const { return world_; }
  // The poses the floor estimate has (or had) so far.
  int ground_poses() const { return ground_.frames(); }
  // At the end of a run: the world frame, estimated now from the poses there
  // are when fewer than ground_frames came (a level camera when none).
  WorldFrame Final();

 private:
  WorldOptions options_;
  GroundEstimator ground_;
  std::optional<WorldFrame> world_;
};

// In frame order: one body per track (settings.track_body: the bones of the
// track's running mean scales), the joints in the camera (--frame world /
// camera), the One Euro filters (settings.smoothing), the world frame.
class SmoothStage {
 public:
  SmoothStage(const std::array<double, kNumBones>& mean_bone_length, const FrameStageSettings& settings)
      : mean_bone_length_(mean_bone_length), settings_(settings), placement_(settings.world) {}
  JobPtr operator()(JobPtr job);
  WorldPlacement& placement() { return placement_; }
  const WorldPlacement& placement() const { return placement_; }

 private:
  void KeepOneBody(FrameJob* job) const;
  void Filter(FrameJob* job) const;

  std::array<double, kNumBones> mean_bone_length_;
  const FrameStageSettings& settings_;
  WorldPlacement placement_;
};

// The overlay frame of a job (job->rendered): the reprojected skeletons on
// the picture and the 3D panel (in the world frame with the floor and the
// paths once it is known).
class RenderStage {
 public:
  RenderStage(const OverlayRenderer& renderer, const FrameStageSettings& settings)
      : renderer_(renderer), settings_(settings) {}
  JobPtr operator()(JobPtr job) const;

 private:
  const OverlayRenderer& renderer_;
  const FrameStageSettings& settings_;
};

}  // namespace plcr
