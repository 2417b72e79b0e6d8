// One track's frames in order, as plcr video reconstructs them: the warm start
// from the previous frame (TrackWarmStart), one body per track (TrackBody: the
// running geometric mean of the frames' bone scales), the One Euro filters on
// the joints (JointsOneEuro), and the view frame of the outputs (x right, y up,
// z towards the camera, cm, the origin at the image centre at the subject's
// depth). TrackReconstructor puts them together for a caller that has one
// track's frames one after the other (plcr eval --protocol sequence); the
// video's graph (pipeline/video_stages.h) runs the same pieces in its own
// stages. Eigen only.
#pragma once

#include "reconstruct/body.h"
#include "reconstruct/one_euro.h"
#include "reconstruct/reconstruct.h"

#include <Eigen/Core>

#include <array>
#include <limits>
#include <string>

namespace plcr {

// The view frame: x right, y up, z towards the camera, cm; the origin at the
// image centre at the subject's depth (weak perspective: no absolute depth).
JointPositions ToViewFrame(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                           const Eigen::Vector2d& image_centre);
// Where view-frame joint l falls in the image: centre + scale (x, -y).
Eigen::Vector2d ViewToImage(const JointPositions& joints_in_view, int l, double scale, const Eigen::Vector2d& centre);
// RMS pixel error of view-frame joints against an observation (NaN: no joint observed).
double ViewReprojectionError(const JointPositions& joints_in_view, double scale, const Eigen::Vector2d& centre,
                             const Observation& observation);
// joints_in_view moved in x and y by the least-squares 2D translation to the
// observation (the weighted mean residual): where a pose whose bones were
// changed after the fit projects best (unchanged when no joint is observed).
JointPositions FitViewTranslation(const JointPositions& joints_in_view, double scale, const Eigen::Vector2d& centre,
                                  const Observation& observation);
// joints with every bone at mean_length times its body group's scale (directions kept).
JointPositions WithBoneLengths(const JointPositions& joints, const std::array<double, kNumBones>& mean_length,
                               const BodyScales& body);

// The warm start a track carries: the previous reconstructed frame's anchor,
// camera and score, used while the gap to it is at most kMaxWarmGapFrames.
class TrackWarmStart {
 public:
  static constexpr int kMaxWarmGapFrames = 2;
  // The warm start for `frame`, or nullptr (none yet, the last frame failed, or too far back).
  const WarmStart* For(int frame) const { return have_ && frame - last_frame_ <= kMaxWarmGapFrames ? &warm_ : nullptr; }
  // After reconstructing `frame`: ok = Reconstruct succeeded.
  void Update(int frame, bool ok, const ReconstructResult& result);

 private:
  bool have_ = false;
  WarmStart warm_;
  int last_frame_ = -1000;
};

// One body per track: the running geometric mean of its frames' bone scales.
class TrackBody {
 public:
  // Adds a frame's scales; returns the mean over the frames so far.
  BodyScales Add(const BodyScales& frame_body);
  int frames() const { return frames_; }

 private:
  std::array<double, kNumBodyGroups> log_sum_{};
  int frames_ = 0;
};

// A One Euro filter per coordinate of the 18 joints.
class JointsOneEuro {
 public:
  explicit JointsOneEuro(const OneEuroParameters& parameters = OneEuroParameters{});
  // Filters joints in place; dt in seconds since the last call (<= 0: starts anew).
  void Filter(JointPositions* joints, double dt);
  void Reset();

 private:
  std::array<OneEuroFilter, kPoseDim> filters_;
};

// What a track's frames go through after the reconstruction (the defaults of plcr video).
struct TrackOptions {
  bool warm_start = true;
  bool track_body = false;
  bool smoothing = true;
  OneEuroParameters one_euro{3.0, 0.05, 1.0};
  bool Check(std::string* error) const;
};

// One frame of a track.
struct TrackStep {
  bool ok = false;
  ReconstructResult result;  // the reconstruction (joints_in_model unsmoothed, the model's bones)
  // The output joints in the view frame: with track_body the track's bones (moved to
  // fit the 2D best, FitViewTranslation), then smoothed.
  JointPositions joints_in_view = JointPositions::Constant(std::numeric_limits<double>::quiet_NaN());
  double reprojection_error = std::numeric_limits<double>::quiet_NaN();  // px, of joints_in_view
};

// A track's frames reconstructed one after another in frame order, as plcr
// video does with its default options (warm start, One Euro on the view
// joints; one body per track when asked). A failed frame resets the filters
// and the warm start.
class TrackReconstructor {
 public:
  TrackReconstructor(const ReconstructionModel& model, const ReconstructOptions& reconstruct,
                     const TrackOptions& options, const Eigen::Vector2d& image_centre);
  TrackStep Step(int frame, double time_s, const Observation& observation);

 private:
  const ReconstructionModel& model_;
  ReconstructOptions reconstruct_;
  TrackOptions options_;
  Eigen::Vector2d image_centre_;
  TrackWarmStart warm_;
  TrackBody body_;
  JointsOneEuro filter_;
  double last_time_s_ = -1e9;
};

}  // namespace plcr
