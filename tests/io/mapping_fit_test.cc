// plcr mapping's fit from the files (io/mapping_fit.h) on a clip made with
// known offsets.
#include "io/mapping_fit.h"

#include "io/bvh.h"
#include "io/mapping_file.h"
#include "io/synth_scene.h"
#include "../common/test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;

// plcr mapping's fit on a clip whose keypoints sit where the bundled BODY_25
// mapping says a detector puts them: the reprojection error through the
// mapping falls from round 0 (none) to the last, and the neck's offset comes
// back with its sign and roughly its size.
TEST(FitKeypointMapping, LearnsTheOffsetsAClipWasMadeWith) {
  const MotionClip clip = LoadMotionClip(test::TestData("cmu_02_01_head.bvh"));
  ASSERT_GE(clip.joints_in_world.size(), 40u);
  const std::vector<JointPositions> poses(clip.joints_in_world.begin(), clip.joints_in_world.begin() + 40);
  const KeypointMappingFile bundled = ReadKeypointMapping(BundledMappingPath("body25"));
  SynthSceneOptions scene_options;
  scene_options.noise_px = 0.5;
  scene_options.drop = 0;
  const SynthScene scene = MakeSynthScene(poses, 30, bundled.offsets, scene_options);
  test::TempDir dir;
  const std::string folder = dir / "openpose";
  fs::create_directories(folder);
  for (size_t f = 0; f < scene.frames.size(); ++f)
    std::ofstream(fmt::format("{}/clip_{:012d}_keypoints.json", folder, f)) << SynthOpenPoseJson(scene.frames[f]);
  MappingFitOptions options;
  options.keypoints = {folder};
  options.rounds = 2;
  std::string why;
  ASSERT_TRUE(options.Check(&why)) << why;
  int progress_calls = 0;
  const MappingFitSummary s = FitKeypointMapping(options, [&](int, int, int) { ++progress_calls; });
  EXPECT_EQ(s.layout, "body25");
  EXPECT_EQ(s.detections, 40);
  ASSERT_EQ(s.rounds.size(), 3u);
  EXPECT_LT(s.rounds.back().mean_reprojection_px, s.rounds.front().mean_reprojection_px);
  EXPECT_GT(progress_calls, 0);
  const double truth_y = bundled.offsets.offset_in_model[kNeck].y();
  ASSERT_LT(truth_y, -2);
  EXPECT_NEAR(s.mapping.offsets.offset_in_model[kNeck].y(), truth_y, 0.5 * std::abs(truth_y));
  MappingFitOptions bad = options;
  bad.rounds = 0;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_NE(why.find("rounds"), std::string::npos) << why;
}

}  // namespace
}  // namespace plcr
