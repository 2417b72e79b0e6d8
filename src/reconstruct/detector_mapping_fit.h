// The fit of plcr mapping on detections in memory: alternating the
// reconstruction of every detection (with the offsets so far) and the linear
// least-squares fit of the offsets over every detection reconstructed
// (KeypointOffsetFitter, detector_mapping.h). Reading the detector's files
// and the mapping file's record: io/mapping_fit.h.
#pragma once

#include "reconstruct/detector_mapping.h"
#include "reconstruct/reconstruct.h"
#include "skeleton/observation.h"

#include <functional>
#include <string>
#include <vector>

namespace plcr {

struct MappingFitRound {
  // Of the detections used, with the offsets of the round before (round 0:
  // none): reprojection error against the detector's points through the
  // mapping, pixels and per box height (the detection's 2D vertical extent).
  double mean_reprojection_px = 0;
  double mean_reprojection_per_box = 0;
  int detections = 0;
  KeypointOffsets offsets;  // fitted after this round's reconstruction
};

// Called as detections are reconstructed: round (0 to rounds), the
// detections done in it so far and their total (every 50th and the last).
using MappingFitProgress = std::function<void(int round, int done, int total)>;

// rounds + 1 rounds: round r reconstructs every detection with method and
// the offsets fitted in round r - 1 (round 0: none), measures the
// reprojection error of those that succeeded, and, but for the last, fits
// new offsets to them (their layout: `layout`); the last round only
// evaluates the final offsets, which it carries. box_heights[i] (pixels,
// > 0) is detection i's 2D vertical extent. The detections are
// reconstructed in parallel in the calling thread's arena; the results do
// not depend on the number of threads.
std::vector<MappingFitRound> FitOffsetsByRounds(const ReconstructionModel& model, const ReconstructOptions& method,
                                                const std::vector<Observation>& detections,
                                                const std::vector<double>& box_heights, const std::string& layout,
                                                int rounds, const OffsetFitOptions& fit,
                                                const MappingFitProgress& progress = {});

}  // namespace plcr
