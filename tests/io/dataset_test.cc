// Datasets: "DIR[:MANIFEST][@HZ]" and each set's own pose rate (the weight of
// a set in a mix), read from the two short CMU fixtures (120 Hz and 30 Hz).
#include "io/dataset.h"
#include "../common/expect_error.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace plcr {
namespace {

namespace fs = std::filesystem;

TEST(DatasetSource, ParsesManifestAndOwnPoseRate) {
  const DatasetSource plain = DatasetSource::Parse("sets/cmu/bvh");
  EXPECT_EQ(plain.data_dir, "sets/cmu/bvh");
  EXPECT_EQ(plain.manifest, "");
  EXPECT_EQ(plain.pose_rate, 0);
  const DatasetSource rated = DatasetSource::Parse("sets/cmu/bvh:m.csv@7.5");
  EXPECT_EQ(rated.data_dir, "sets/cmu/bvh");
  EXPECT_EQ(rated.manifest, "m.csv");
  EXPECT_EQ(rated.pose_rate, 7.5);
  EXPECT_EQ(rated.ToString(), "sets/cmu/bvh:m.csv@7.5");
  EXPECT_EQ(DatasetSource::Parse(rated.ToString()).pose_rate, 7.5);
  // An '@' not followed by a number belongs to the path.
  const DatasetSource at_in_path = DatasetSource::Parse("me@host/bvh");
  EXPECT_EQ(at_in_path.data_dir, "me@host/bvh");
  EXPECT_EQ(at_in_path.pose_rate, 0);
  test::ExpectError<OptionError>([] { DatasetSource::Parse("sets/cmu/bvh@0"); }, {"sets/cmu/bvh@0", "(0, 1000]"});
  test::ExpectError<OptionError>([] { DatasetSource::Parse("sets/cmu/bvh@-3"); }, {"-3"});
}

TEST(LoadDatasets, EachSetKeepsItsOwnPoseRate) {
  test::TempDir dir;
  for (const char* name : {"a", "b"}) {
    const fs::path set = dir / name;
    fs::create_directories(set);
    fs::copy_file(test::TestData("cmu_02_01_head.bvh"), set / "02_01.bvh");  // 120 Hz
    fs::copy_file(test::TestData("cmu_16_01_head.bvh"), set / "16_01.bvh");  // 30 Hz
    test::WriteText((set / "manifest.csv").string(),
                    "category,role,subject,trial\nwalking,main,02,02_01\njumping,main,16,16_01\n");
  }
  DatasetSelection every_frame;
  every_frame.stride = 1;
  const Dataset whole = LoadDatasets({DatasetSource::Parse(dir / "a")}, every_frame);
  ASSERT_EQ(whole.trials.size(), 2u);
  const size_t frames_120hz = whole.trials[0].clip.joints_in_world.size();
  const size_t frames_30hz = whole.trials[1].clip.joints_in_world.size();
  ASSERT_GT(frames_120hz, 24u);
  ASSERT_GT(frames_30hz, 24u);
  auto kept = [](size_t frames, size_t stride) { return (frames + stride - 1) / stride; };

  DatasetSelection selection;
  selection.pose_rate = 30;
  const Dataset mixed =
      LoadDatasets({DatasetSource::Parse(dir / "a" + "@10"), DatasetSource::Parse(dir / "b")}, selection);
  ASSERT_EQ(mixed.trials.size(), 4u);
  // Set a at 10 Hz: every 12th frame of the 120 Hz file, every 3rd of the 30 Hz one.
  EXPECT_EQ(mixed.trials[0].stride, 12);
  EXPECT_EQ(mixed.trials[0].clip.joints_in_world.size(), kept(frames_120hz, 12));
  EXPECT_EQ(mixed.trials[1].stride, 3);
  EXPECT_EQ(mixed.trials[1].clip.joints_in_world.size(), kept(frames_30hz, 3));
  // Set b at the selection's 30 Hz: every 4th and every frame.
  EXPECT_EQ(mixed.trials[2].stride, 4);
  EXPECT_EQ(mixed.trials[2].clip.joints_in_world.size(), kept(frames_120hz, 4));
  EXPECT_EQ(mixed.trials[3].stride, 1);
  EXPECT_EQ(mixed.trials[3].clip.joints_in_world.size(), frames_30hz);
  EXPECT_NEAR(mixed.trials[0].clip.frame_time, 0.1, 1e-4);
  // A stride in the selection wins over every set's rate.
  selection.stride = 2;
  const Dataset strided = LoadDatasets({DatasetSource::Parse(dir / "a" + "@10")}, selection);
  EXPECT_EQ(strided.trials[0].stride, 2);
  EXPECT_EQ(strided.trials[1].stride, 2);
}

}  // namespace
}  // namespace plcr
