#include "pipeline/video_stages.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <limits>

namespace plcr {

TrackState::TrackState(const OneEuroParameters& one_euro)
    // The same filter on metres: beta scales with the speed's unit.
    : filters(one_euro),
      camera_filters(
          OneEuroParameters{one_euro.min_cutoff, one_euro.beta / kMetresPerModelUnit, one_euro.derivative_cutoff}) {}

// ---------------------------------------------------------------------------
// ReconstructStage

JobPtr ReconstructStage::operator()(JobPtr job) const {
  job->results.resize(job->people.size());
  tbb::parallel_for(size_t(0), job->people.size(), [&](size_t k) { ReconstructTrack(*job, k); });
  return job;
}

void ReconstructStage::ReconstructTrack(FrameJob& job, size_t k) const {
  const Detection& d = job.people[k];
  TrackResult& r = job.results[k];
  r.track = d.track;
  r.observed = d.observation;
  TrackState* state = settings_.warm_start ? job.states[k] : nullptr;
  ReconstructResult result;
  const auto start = std::chrono::steady_clock::now();
  r.ok = Reconstruct(options_, model_, d.observation, &result, state ? state->warm_start.For(job.frame) : nullptr);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.status = r.ok ? "ok" : TerminationName(result.termination);
  const bool placed = settings_.world.frame != OutputFrame::kView;
  if (r.ok) {
    r.joints_in_view = ToViewFrame(result.joints_in_model, result.camera, settings_.image_centre);
    r.scale = result.camera.scale;
    r.reprojection_error = result.reprojection_rmse;
    r.anchor = result.anchor_node;
    r.joints_in_model = result.joints_in_model;
    if (settings_.track_body || placed)
      r.fitted = options_.keypoint_offsets ? ToModelJoints(d.observation, result.camera, *options_.keypoint_offsets)
                                           : d.observation;
    if (settings_.track_body) r.body = FitBodyScales(result.joints_in_model, result.camera, r.fitted, BodyFitOptions{});
    if (placed)
      r.pose_in_camera =
          PlaceInCamera(settings_.world, settings_.intrinsics, result.joints_in_model, result.camera, r.fitted);
  }
  if (state) state->warm_start.Update(job.frame, r.ok, result);
}

// ---------------------------------------------------------------------------
// WorldPlacement

WorldPlacement::WorldPlacement(const WorldOptions& world) : options_(world) {
  if (options_.frame == OutputFrame::kWorld && !options_.ground) world_ = LevelCameraFrame();
}

void WorldPlacement::Place(FrameJob* job) {
  if (!world_) {
    for (const TrackResult& r : job->results)
      if (r.ok) ground_.Add(r.pose_in_camera.camera_from_model, r.joints_in_camera);
    if (ground_.frames() >= options_.ground_frames) world_ = ground_.Estimate();
  }
  job->world = world_;
  if (!world_) return;
  for (size_t k = 0; k < job->results.size(); ++k) {
    TrackResult& r = job->results[k];
    if (!r.ok) continue;
    std::deque<Eigen::Vector2d>& path = job->states[k]->path;
    const Eigen::Vector3d waist =
        world_->ToWorld(Eigen::Vector3d(r.joints_in_camera.col(kWaist))) / kMetresPerModelUnit;
    path.emplace_back(waist.x(), waist.z());
    if (path.size() > kPathFrames) path.pop_front();
    r.path_on_floor.assign(path.begin(), path.end());
  }
}

WorldFrame WorldPlacement::Final() {
  if (!world_) world_ = ground_.Estimate();
  return world_ ? *world_ : LevelCameraFrame();
}

// ---------------------------------------------------------------------------
// SmoothStage

JobPtr SmoothStage::operator()(JobPtr job) {
  if (settings_.track_body) KeepOneBody(job.get());
  if (settings_.world.frame != OutputFrame::kView)
    for (TrackResult& r : job->results)
      if (r.ok) r.joints_in_camera = JointsInCamera(r.joints_in_model, r.pose_in_camera);
  if (settings_.smoothing) Filter(job.get());
  if (settings_.world.frame == OutputFrame::kWorld) placement_.Place(job.get());
  return job;
}

// One body per track: every frame's bones get the model's lengths times
// the track's scales so far (a running geometric mean, in frame order).
void SmoothStage::KeepOneBody(FrameJob* job) const {
  for (size_t k = 0; k < job->results.size(); ++k) {
    TrackResult& r = job->results[k];
    if (!r.ok) continue;
    TrackState& state = *job->states[k];
    const BodyScales body = state.body.Add(r.body);
    r.joints_in_view = FitViewTranslation(WithBoneLengths(r.joints_in_view, mean_bone_length_, body), r.scale,
                                          settings_.image_centre, r.fitted);
    r.joints_in_model = WithBoneLengths(r.joints_in_model, mean_bone_length_, body);
    r.reprojection_error = ViewReprojectionError(r.joints_in_view, r.scale, settings_.image_centre, r.fitted);
  }
}

// One Euro on the view-frame joints (and the camera-frame ones); a failed
// frame resets the track's filters.
void SmoothStage::Filter(FrameJob* job) const {
  const bool placed = settings_.world.frame != OutputFrame::kView;
  for (size_t k = 0; k < job->results.size(); ++k) {
    TrackResult& r = job->results[k];
    TrackState& state = *job->states[k];
    if (r.ok) {
      const double dt = job->time_s - state.last_smoothed_time;
      state.filters.Filter(&r.joints_in_view, dt);
      if (placed) state.camera_filters.Filter(&r.joints_in_camera, dt);
    } else {
      state.filters.Reset();
      state.camera_filters.Reset();
    }
    state.last_smoothed_time = job->time_s;
  }
}

// ---------------------------------------------------------------------------
// RenderStage

JobPtr RenderStage::operator()(JobPtr job) const {
  std::vector<TrackDrawing> drawings;
  for (const TrackResult& r : job->results) {
    TrackDrawing d;
    d.track = r.track;
    d.reconstructed = r.ok;
    d.observed = r.observed;
    d.joints_in_view = r.joints_in_view;
    if (r.ok)
      for (int l = 0; l < kNumJoints; ++l)
        d.reprojected.col(l) = ViewToImage(r.joints_in_view, l, r.scale, settings_.image_centre);
    if (r.ok && job->world) {  // the panel in the world frame: the floor and the paths
      d.in_world = true;
      d.joints_in_view = job->world->ToWorld(r.joints_in_camera) / kMetresPerModelUnit;
      d.path_on_floor = r.path_on_floor;
    }
    drawings.push_back(d);
  }
  renderer_.Render(job->image, drawings, job->frame, job->time_s, &job->rendered);
  return job;
}

}  // namespace plcr
