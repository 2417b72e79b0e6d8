// End to end through the plcr executable: train on the two short CMU fixtures
// (both rigs), then `plcr model info`, and the errors a user sees.
#include "io/model_file.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace plcr {
namespace {

namespace fs = std::filesystem;

void MakeDataFolder(const test::TempDir& dir) {
  fs::create_directories(dir / "data");
  fs::copy_file(test::TestData("cmu_02_01_head.bvh"), dir / "data/02_01.bvh");
  fs::copy_file(test::TestData("cmu_16_01_head.bvh"), dir / "data/16_01.bvh");
  std::ofstream(dir / "data/manifest.csv") << "category,role,subject,trial\r\n"
                                              "walking,main,02,02_01\r\n"
                                              "jumping,main,16,16_01\r\n"
                                              "walking,opt,02,02_02\r\n";
}

TEST(TrainCommand, TrainsOnBothRigsAndModelInfoReadsIt) {
  test::TempDir dir;
  MakeDataFolder(dir);
  const test::CommandResult train = test::RunPlcr("train --data " + (dir / "data") + " --stride 1 --out " +
                                                  (dir / "m.plcr") + " --min-node-size 20 --min-child-size 5");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_NE(train.output.find("80 poses from 2 trials"), std::string::npos) << train.output;
  const PoseModel model = ReadModel(dir / "m.plcr");
  EXPECT_EQ(model.data.num_poses, 80);  // 40 + 40: the T-pose of 02_01 dropped
  EXPECT_EQ(model.data.poses_per_category.at("walking"), 40);
  EXPECT_EQ(model.data.poses_per_category.at("jumping"), 40);
  EXPECT_EQ(model.training_options.at("stride"), "1");
  EXPECT_EQ(model.training_options.at("min_node_size"), "20");
  EXPECT_GT(model.NumNodes(), 1);
  // Bone lengths are in centimetres for both rigs: a thigh of 30-55 cm.
  EXPECT_GT(model.skeleton.mean_bone_length()[kRKnee - 1], 30.0);
  EXPECT_LT(model.skeleton.mean_bone_length()[kRKnee - 1], 55.0);

  const test::CommandResult info = test::RunPlcr("model info " + (dir / "m.plcr"));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find(std::to_string(model.NumNodes()) + " nodes"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find(ModelId(model)), std::string::npos);
  EXPECT_NE(info.output.find("min_node_size"), std::string::npos);
}

TEST(TrainCommand, ErrorsNameTheProblem) {
  test::TempDir dir;
  MakeDataFolder(dir);
  const auto missing = test::RunPlcr("train --data " + (dir / "nothing"));
  EXPECT_EQ(missing.exit_code, 3) << missing.output;  // no manifest to be found
  EXPECT_NE(missing.output.find("--manifest"), std::string::npos) << missing.output;

  const auto bad_stride = test::RunPlcr("train --data " + (dir / "data") + " --stride 0");
  EXPECT_EQ(bad_stride.exit_code, 3) << bad_stride.output;
  EXPECT_NE(bad_stride.output.find("stride"), std::string::npos);

  const auto unwritable = test::RunPlcr("train --data " + (dir / "data") + " --out " + (dir / "no/such/dir/m.plcr"));
  EXPECT_EQ(unwritable.exit_code, 4) << unwritable.output;
  EXPECT_NE(unwritable.output.find("no/such/dir/m.plcr"), std::string::npos);

  std::ofstream(dir / "data/manifest.csv", std::ios::app) << "running,main,09,09_99\n";
  const auto no_trial = test::RunPlcr("train --data " + (dir / "data"));
  EXPECT_EQ(no_trial.exit_code, 2) << no_trial.output;
  EXPECT_NE(no_trial.output.find("09_99"), std::string::npos) << no_trial.output;
  EXPECT_NE(no_trial.output.find("line 5"), std::string::npos) << no_trial.output;

  std::ofstream(dir / "broken.plcr") << "PLCRMODL but not really";
  const auto broken = test::RunPlcr("model info " + (dir / "broken.plcr"));
  EXPECT_EQ(broken.exit_code, 2) << broken.output;
  EXPECT_NE(broken.output.find("broken.plcr"), std::string::npos);

  const auto unknown = test::RunPlcr("train --no-such-flag");
  EXPECT_GE(unknown.exit_code, 100) << unknown.output;  // CLI11's own codes
}

}  // namespace
}  // namespace plcr
