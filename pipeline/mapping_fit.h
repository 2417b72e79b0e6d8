// `plcr mapping`: learns where a detector's keypoints sit relative to the
// model's joints (reconstruct/detector_mapping.h) from its output on real
// video, by alternating reconstruction (with the offsets so far) and the
// linear least-squares fit of the offsets over every detection used.
#pragma once

#include "io/keypoints.h"
#include "io/mapping_file.h"
#include "reconstruct/detector_mapping.h"

#include <functional>
#include <string>
#include <vector>

namespace plcr {

struct MappingFitOptions {
  std::vector<std::string> keypoints;  // OpenPose folders / COCO JSON / CSV, all of one layout
  std::string model;                   // "" = the bundled default
  std::string method = "default";
  int rounds = 3;                // fits (each after a reconstruction of every detection)
  int max_detections = 1500;     // per input, evenly spread over its frames (0 = all)
  int min_observed_joints = 12;  // detections with fewer observed joints are not used
  OffsetFitOptions fit;
  KeypointReadOptions read;
  bool Check(std::string* error) const;
};

struct MappingFitRound {
  // Of the detections used, with the offsets of the round before (round 0:
  // none): reprojection error against the detector's points through the
  // mapping, pixels and per box height (the detection's 2D vertical extent).
  double mean_reprojection_px = 0;
  double mean_reprojection_per_box = 0;
  int detections = 0;
  KeypointOffsets offsets;  // fitted after this round's reconstruction
};

struct MappingFitSummary {
  std::string layout;
  int detections = 0;                   // used per round
  std::vector<MappingFitRound> rounds;  // rounds + 1: the last one only evaluates the final offsets
  KeypointMappingFile mapping;          // the final offsets and how they were made
  double seconds = 0;
};

using MappingFitProgress = std::function<void(int round, int done, int total)>;
MappingFitSummary FitKeypointMapping(const MappingFitOptions& options, const MappingFitProgress& progress = {});

}  // namespace plcr
