#include "skeleton/keypoints_2d.h"

#include <fmt/format.h>

namespace plcr {

std::string ConfidenceClamps::Warning() const {
  if (count == 0) return "";
  return fmt::format("{} keypoint {} above 1 clamped to 1 (first: {})", count,
                     count == 1 ? "confidence" : "confidences", first);
}

int KeypointSequence::NumDetections() const {
  int n = 0;
  for (const KeypointFrame& f : frames) n += static_cast<int>(f.people.size());
  return n;
}

Eigen::AlignedBox2d ObservedBox(const Observation& observation) {
  Eigen::AlignedBox2d box;  // empty
  for (int j = 0; j < kNumJoints; ++j)
    if (observation.weights[j] > 0) box.extend(Eigen::Vector2d(observation.keypoints_in_image.col(j)));
  return box;
}

}  // namespace plcr
