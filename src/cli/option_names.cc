#include "cli/option_names.h"

#include "util/option_names.h"

namespace plcr {

const std::vector<std::pair<std::string_view, std::string_view>>& CommandLineOptionNames() {
  // Fields without a flag (tracking.max_cost, tracking.min_common_joints,
  // tracking.stitch_max_cost, tracking.max_live_tracks) keep their field names.
  static const std::vector<std::pair<std::string_view, std::string_view>> names = {
      {"data.manifest", "--manifest"},
      {"data.sources", "--data"},
      {"eval.clip_frames", "--clip-frames"},
      {"eval.clips_per_trial", "--clips-per-trial"},
      {"eval.folds", "--folds"},
      {"eval.json", "--json"},
      {"eval.lambdas", "--lambdas"},
      {"eval.max_poses_per_round", "--max-poses-per-round"},
      {"eval.merge", "--merge"},
      {"eval.methods", "--methods"},
      {"eval.noise", "--noise"},
      {"eval.noise_methods", "--noise-methods"},
      {"eval.pose_rate", "--pose-rate"},
      {"eval.protocol", "--protocol"},
      {"eval.shard", "--shard"},
      {"eval.stride", "--stride"},
      {"eval.threads", "--threads"},
      {"keypoint_mapping", "--mapping"},
      {"mapping.keypoints", "--keypoints"},
      {"mapping.max_detections", "--max-detections"},
      {"mapping.method", "--method"},
      {"mapping.min_observed_joints", "--min-joints"},
      {"mapping.rounds", "--rounds"},
      {"model", "--model"},
      {"out_dir", "--out"},
      {"overlay.panel_scale", "--panel-scale"},
      {"read.image_size", "--image-size"},
      {"read.layout", "--keypoint-layout"},
      {"stream.idle_timeout_seconds", "--idle-timeout"},
      {"tracking.max_gap", "--track-max-gap"},
      {"tracking.max_tracks", "--max-tracks"},
      {"tracking.min_track_frames", "--min-track-frames"},
      {"tracking.stitch_max_gap", "--track-stitch-gap"},
      {"video.canvas", "--canvas"},
      {"video.export", "--export"},
      {"video.follow", "--follow"},
      {"video.format", "--format"},
      {"video.fps", "--fps"},
      {"video.keypoints", "--keypoints"},
      {"video.max_frames_in_flight", "--max-frames-in-flight"},
      {"video.method", "--method"},
      {"video.no_bvh", "--no-bvh"},
      {"video.one_euro.beta", "--one-euro-beta"},
      {"video.one_euro.min_cutoff", "--one-euro-min-cutoff"},
      {"video.out_dir", "--out"},
      {"video.report", "--report"},
      {"video.report.max_plot_points", "--report-plot-points"},
      {"video.stream_max_tracks", "--max-tracks"},
      {"video.stream_track_delay", "--stream-track-delay"},
      {"video.threads", "--threads"},
      {"video.video", "--video"},
      {"world.focal_px", "--focal-px"},
      {"world.fov_deg", "--fov-deg"},
      {"world.ground_frames", "--ground-frames"},
  };
  return names;
}

void NameOptionsAsOnTheCommandLine() {
  for (const auto& [field, flag] : CommandLineOptionNames()) SetOptionName(field, flag);
}

}  // namespace plcr
