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
  const test::CommandResult train = test::RunPlcr("train --data " + (dir / "data") + " --role main --stride 1 --out " +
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

// Two sets at once: the CMU fixtures (120 and 30 fps) and a Human3.6M
// fixture (10 fps) with its manifest elsewhere, subsampled to one pose rate.
TEST(TrainCommand, TrainsOnSeveralDatasetsAtOnePoseRate) {
  test::TempDir dir;
  MakeDataFolder(dir);
  fs::create_directories(dir / "h36m/bvh");
  fs::copy_file(test::TestData("h36m_s1_sitting_1_2frames.bvh"), dir / "h36m/bvh/S1_sitting_1.bvh");
  std::ofstream(dir / "h36m.csv") << "category,role,subject,trial\nsitting,train,S1,S1_sitting_1\n";
  const test::CommandResult train =
      test::RunPlcr("train --data " + (dir / "data") + " --data " + (dir / "h36m") + ":" + (dir / "h36m.csv") +
                    " --role main,train --pose-rate 10 --out " + (dir / "m.plcr") +
                    " --min-node-size 10 --min-child-size 5 --name mixed");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const PoseModel model = ReadModel(dir / "m.plcr");
  // 02_01 at 120 fps, every 12th of its 40 frames: 4; 16_01 at 30 fps, every 3rd of 40: 14;
  // the 10 fps Human3.6M file keeps both of its frames.
  EXPECT_EQ(model.data.poses_per_category.at("walking"), 4);
  EXPECT_EQ(model.data.poses_per_category.at("jumping"), 14);
  EXPECT_EQ(model.data.poses_per_category.at("sitting"), 2);
  EXPECT_EQ(model.data.num_trials, 3);
  EXPECT_EQ(model.training_options.at("pose_rate"), "10");
  EXPECT_EQ(model.training_options.at("roles"), "main,train");
  EXPECT_EQ(model.metadata.at("sources"), "data h36m");
  EXPECT_EQ(model.metadata.at("name"), "mixed");
  EXPECT_NE(model.metadata.at("license").find("RESEARCH ONLY"), std::string::npos);
  const test::CommandResult info = test::RunPlcr("model info " + (dir / "m.plcr"));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("license    RESEARCH ONLY"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("10 poses per second"), std::string::npos) << info.output;

  // Only the categories asked for; a CMU-only model is not marked research-only.
  const test::CommandResult walking = test::RunPlcr("train --data " + (dir / "data") +
                                                    " --role main --categories "
                                                    "jumping --out " +
                                                    (dir / "j.plcr") + " --min-node-size 10 --min-child-size 5");
  ASSERT_EQ(walking.exit_code, 0) << walking.output;
  const PoseModel jumping = ReadModel(dir / "j.plcr");
  EXPECT_EQ(jumping.data.poses_per_category.size(), 1u);
  EXPECT_EQ(jumping.data.poses_per_category.at("jumping"), 40);  // 30 fps file at the default 30 Hz
  EXPECT_EQ(jumping.metadata.at("license").find("RESEARCH ONLY"), std::string::npos);

  // --manifest goes with one --data only.
  const test::CommandResult two = test::RunPlcr("train --data " + (dir / "data") + " --data " + (dir / "h36m") +
                                                " --manifest " + (dir / "h36m.csv"));
  EXPECT_EQ(two.exit_code, 3) << two.output;
  EXPECT_NE(two.output.find("DIR:MANIFEST"), std::string::npos) << two.output;
}

TEST(TrainCommand, ErrorsNameTheProblem) {
  test::TempDir dir;
  MakeDataFolder(dir);
  const auto missing = test::RunPlcr("train --data " + (dir / "nothing"));
  EXPECT_EQ(missing.exit_code, 2) << missing.output;  // the folder itself is named, not a missing manifest
  EXPECT_NE(missing.output.find("nothing: no such directory"), std::string::npos) << missing.output;
  fs::create_directories(dir / "empty");
  const auto no_manifest = test::RunPlcr("train --data " + (dir / "empty"));
  EXPECT_EQ(no_manifest.exit_code, 3) << no_manifest.output;
  EXPECT_NE(no_manifest.output.find("--manifest"), std::string::npos) << no_manifest.output;

  const auto bad_stride = test::RunPlcr("train --data " + (dir / "data") + " --stride -1");
  EXPECT_EQ(bad_stride.exit_code, 3) << bad_stride.output;
  EXPECT_NE(bad_stride.output.find("stride"), std::string::npos);

  const auto unwritable =
      test::RunPlcr("train --data " + (dir / "data") + " --role main --out " + (dir / "no/such/dir/m.plcr"));
  EXPECT_EQ(unwritable.exit_code, 4) << unwritable.output;
  EXPECT_NE(unwritable.output.find("no/such/dir/m.plcr"), std::string::npos);

  std::ofstream(dir / "data/manifest.csv", std::ios::app) << "running,main,09,09_99\n";
  const auto no_trial = test::RunPlcr("train --data " + (dir / "data") + " --role main");
  EXPECT_EQ(no_trial.exit_code, 2) << no_trial.output;
  EXPECT_NE(no_trial.output.find("09_99"), std::string::npos) << no_trial.output;
  EXPECT_NE(no_trial.output.find("line 5"), std::string::npos) << no_trial.output;

  std::ofstream(dir / "broken.plcr") << "PLCRMODL but not really";
  const auto broken = test::RunPlcr("model info " + (dir / "broken.plcr"));
  EXPECT_EQ(broken.exit_code, 2) << broken.output;
  EXPECT_NE(broken.output.find("broken.plcr"), std::string::npos);

  const auto no_role = test::RunPlcr("train --data " + (dir / "data") + " --role wide");
  EXPECT_EQ(no_role.exit_code, 3) << no_role.output;
  EXPECT_NE(no_role.output.find("roles wide"), std::string::npos) << no_role.output;

  const auto unknown = test::RunPlcr("train --no-such-flag");
  EXPECT_GE(unknown.exit_code, 100) << unknown.output;  // CLI11's own codes
}

}  // namespace
}  // namespace plcr
