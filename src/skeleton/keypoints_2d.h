// A detector's 2D keypoints over a clip as plain data: per frame the people
// seen, each the 18 plcr joints (an Observation), its track id and its box.
// The keypoint readers (io/keypoints.h: the formats' names, the layout
// tables, the files) produce it; track association (tracking/tracking.h) and
// plcr video consume it. Eigen only.
#pragma once

#include "skeleton/observation.h"

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace plcr {

// The file formats and detector layouts a sequence was read from (their
// names, sizes and tables: io/keypoints.h).
enum class KeypointFormat { kAuto, kOpenPose, kCoco, kCsv, kMmpose, kMediapipe, kYolo };
// kWholeBody133: COCO-WholeBody, of which the body (the first 17, COCO-17's) is read.
enum class KeypointLayout { kBody25, kCoco18, kCoco17, kPlcr18, kHalpe26, kWholeBody133, kH36m17, kMediapipe33 };

// Keypoint confidences above 1 (a detector's heatmap peak may pass 1: AlphaPose
// writes 1.05) are clamped to 1, so no joint outweighs a sure one, and
// counted: the readers add to this, the commands warn of it.
struct ConfidenceClamps {
  int count = 0;
  std::string first;  // where the first was, with its value: "a.csv:7: column 'confidence': 5"
  void Add(const ConfidenceClamps& other) {
    if (count == 0) first = other.first;
    count += other.count;
  }
  // "N keypoint confidence(s) above 1 clamped to 1 (first: ...)", "" when none.
  std::string Warning() const;
};

struct Detection {
  Observation observation;  // the 18 plcr joints, weight = confidence (0 = missing, position 0, 0)
  int track = -1;           // -1 = untracked
  Eigen::AlignedBox2d box;  // of the observed joints (empty if none)
};

struct KeypointFrame {
  int frame = 0;
  std::vector<Detection> people;  // in the file's order
};

struct KeypointSequence {
  std::string source;  // path read
  KeypointFormat format = KeypointFormat::kAuto;
  KeypointLayout layout = KeypointLayout::kPlcr18;
  bool tracked = false;  // true when every detection has a track id from the file
  // Sorted by frame index, one entry per frame index present in the input
  // (OpenPose: one per file, also for "people": []).
  std::vector<KeypointFrame> frames;
  Eigen::AlignedBox2d extent;  // of every observed joint of every frame (empty if none)
  ConfidenceClamps clamps;     // confidences above 1, clamped to 1

  int NumDetections() const;
};

// The box of the observed joints (weight > 0) of an observation.
Eigen::AlignedBox2d ObservedBox(const Observation& observation);

}  // namespace plcr
