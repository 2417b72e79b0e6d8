// `plcr mapping`: learns where a detector's keypoints sit relative to the
// model's joints (reconstruct/detector_mapping.h) from its output on real
// video: reads the detector's files, picks the well observed detections, runs
// the fit (alternating reconstruction with the offsets so far and the linear
// least-squares fit of the offsets: reconstruct/detector_mapping_fit.h) and
// records how the mapping was made.
#pragma once

#include "io/keypoints.h"
#include "io/mapping_file.h"
#include "reconstruct/detector_mapping.h"
#include "reconstruct/detector_mapping_fit.h"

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

struct MappingFitSummary {
  std::string layout;
  int detections = 0;                   // used per round
  std::vector<MappingFitRound> rounds;  // rounds + 1: the last one only evaluates the final offsets
  KeypointMappingFile mapping;          // the final offsets and how they were made
  double seconds = 0;
};

MappingFitSummary FitKeypointMapping(const MappingFitOptions& options, const MappingFitProgress& progress = {});

}  // namespace plcr
