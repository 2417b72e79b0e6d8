// The long keypoint CSV of `plcr lift` (and `plcr video --format csv`):
//   frame,track,joint,x,y,confidence
// one row per observed joint; joint = a plcr joint name (README "Skeleton, frames and units");
// a missing row = a missing joint. Columns are found by name in the header. Read with
// util/csv.h (the manifest's reader: double-quoted fields, blanks trimmed, blank lines skipped).
#pragma once

#include "skeleton/keypoints_2d.h"
#include "skeleton/observation.h"

#include <string>
#include <vector>

namespace plcr {

struct TrackFrame {
  int frame = 0;
  int track = 0;
  Observation observation;  // weight = confidence (0 where no row)
};

// Frames sorted by (track, frame). Throws InputError with file:line and the
// column on malformed rows, unknown joints, non-numbers, NaN/inf, values
// beyond 1e7 (kMaxAbsKeypointValue), frames outside 0 to kMaxFrameNumber
// (util/limits.h), duplicates; ReadKeypointsCsv also for a file of more than
// kMaxKeypointFileBytes. Negative confidences are an error; those above 1
// are clamped to 1 and counted in *clamps when given.
std::vector<TrackFrame> ParseKeypointsCsv(const std::string& text, const std::string& path,
                                          ConfidenceClamps* clamps = nullptr);
std::vector<TrackFrame> ReadKeypointsCsv(const std::string& path, ConfidenceClamps* clamps = nullptr);

}  // namespace plcr
