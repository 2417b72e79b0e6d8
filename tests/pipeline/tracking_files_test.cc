// Track association (tracking/tracking.h) on a real detector file as io reads
// it: here, as the pipeline is the lowest layer that links both.
#include "io/keypoints.h"
#include "tracking/tracking.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "../common/test_util.h"

namespace plcr {
namespace {

const std::string kSharedDir = test::SharedDir();

TEST(Tracking, RealAlphaPoseFileGetsDistinctIdsPerFrame) {
  const std::string path = test::SharedPath("data/realclips/alphapose-coco17/results.json");
  if (kSharedDir.empty() || !std::filesystem::exists(path)) GTEST_SKIP() << "shared data not found: " << path;
  KeypointSequence s = ReadCocoResults(path, {});
  ASSERT_FALSE(s.tracked);
  const TrackingSummary summary = AssignTracks(&s, {});
  std::map<int, int> lengths;  // track -> detections
  for (const KeypointFrame& f : s.frames) {
    std::set<int> ids;
    for (const Detection& d : f.people) {
      EXPECT_GE(d.track, 0);
      EXPECT_TRUE(ids.insert(d.track).second) << "frame " << f.frame << ": track " << d.track << " twice";
      ++lengths[d.track];
    }
  }
  EXPECT_EQ(summary.tracks, static_cast<int>(lengths.size()));
  EXPECT_EQ(summary.births, summary.tracks);
  int long_tracks = 0, in_long = 0;
  for (const auto& [id, n] : lengths)
    if (n >= 50) ++long_tracks, in_long += n;
  std::printf("AlphaPose tracking: %d tracks, %d births, %d deaths; %d tracks of >= 50 detections hold %d of %d\n",
              summary.tracks, summary.births, summary.deaths, long_tracks, in_long, s.NumDetections());
  // Far fewer tracks than detections: most detections continue a track.
  EXPECT_LT(summary.tracks, s.NumDetections() / 4);
}

}  // namespace
}  // namespace plcr
