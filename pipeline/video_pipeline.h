// `plcr video`: keypoint tracks (+ the video) in; overlay.mp4,
// trajectories.csv, track_<id>.bvh and summary.json out. A oneTBB flow graph
// (docs/architecture.md, "plcr video's parts"):
//   source (KeypointFeed + the video's decoding) -> limiter -> reconstruct
//   (ReconstructStage: frames in parallel, and a frame's tracks in parallel;
//   with the warm start, in frame order, each track from its previous frame)
//   -> sequencer -> smooth (SmoothStage, in frame order) -> render
//   (RenderStage, parallel) -> sequencer -> write (VideoOutputs: video, CSV, BVH).
// Frames in flight are bounded by the limiter, so memory does not grow with
// the video's length.
#pragma once

#include "pipeline/video_options.h"
#include "pipeline/video_summary.h"

#include <functional>

namespace plcr {

using VideoProgress = std::function<void(int done, int total, double elapsed)>;

// Asks running pipelines (those with the default VideoOptions::cancel) to
// stop after the frames in flight (async-signal-safe: it only sets an atomic flag). Outputs are then closed as complete
// up to the last written frame and summary.json says "interrupted".
void RequestVideoStop();
bool VideoStopRequested();

// Runs the whole job; throws InputError/OutputError for bad inputs and
// outputs (nothing complete-looking is left behind), records failed frames.
// Before any work: refuses an input that is one of the outputs (OptionError)
// and locks --out (FolderLock: another run on it fails at once); then removes
// the outputs of an earlier run from --out (overlay.mp4, trajectories.csv,
// summary.json, track_<id>.bvh and leftover temporaries), nothing else. When
// outputs fail, every one is named in the error and in summary.json.
VideoSummary RunVideoPipeline(const VideoOptions& options, const VideoProgress& progress = nullptr);

}  // namespace plcr
