// plcr lift end to end: synthetic poses projected with known cameras, written
// as the long CSV, lifted with the bundled-format model trained here.
#include "io/model_file.h"
#include "model/train.h"
#include "skeleton/synthetic.h"
#include "../common/synthetic_model.h"
#include "../common/test_util.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

namespace plcr {
namespace {

TEST(LiftCommand, LiftsSyntheticTracksAndMarksFailedFrames) {
  test::TempDir dir;
  const test::SyntheticSet set = test::SyntheticTrainingSet({SyntheticFamily::kWalk, SyntheticFamily::kJump}, 200, 12);
  const std::vector<JointPositions>& poses = set.poses;
  WriteModel(test::TrainSyntheticModel(set, 3), dir / "m.plcr");
  // Two tracks of 5 frames; track 1 frame 3 has only 3 joints.
  std::ostringstream csv;
  csv << "frame,track,joint,x,y,confidence\n";
  for (int track = 0; track < 2; ++track)
    for (int frame = 0; frame < 5; ++frame) {
      const JointPositions& pose = poses[track * 200 + frame * 7];
      const Eigen::Matrix<double, 2, 3> m =
          1.8 * Eigen::AngleAxisd(0.4 * frame, Eigen::Vector3d::UnitY()).toRotationMatrix().topRows<2>();
      for (int l = 0; l < kNumJoints; ++l) {
        if (track == 1 && frame == 3 && l > 2) continue;
        const Eigen::Vector2d p = m * pose.col(l) + Eigen::Vector2d(300, 200);
        csv << fmt::format("{},{},{},{},{},0.9\n", frame, track, JointName(l), p.x(), -p.y() + 400);
      }
    }
  std::ofstream(dir / "in.csv") << csv.str();
  const test::CommandResult run = test::RunPlcr("lift --model " + (dir / "m.plcr") + " --input " + (dir / "in.csv") +
                                                " --output " + (dir / "out.csv"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("10 frames in 2 tracks, 1 failed"), std::string::npos) << run.output;
  std::ifstream in(dir / "out.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame,track,joint,x,y,z,reprojection_error,anchor,status");
  int rows = 0, failed_rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    if (line.find("too_few_joints") != std::string::npos) {
      ++failed_rows;
      EXPECT_NE(line.find("nan"), std::string::npos) << line;
      EXPECT_EQ(line.rfind("3,1,", 0), 0u) << line;
    }
  }
  EXPECT_EQ(rows, 10 * kNumJoints);
  EXPECT_EQ(failed_rows, kNumJoints);

  const auto missing = test::RunPlcr("lift --model " + (dir / "m.plcr") + " --input " + (dir / "nope.csv") +
                                     " --output " + (dir / "o.csv"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("nope.csv: no such file"), std::string::npos) << missing.output;
  const auto bad_method = test::RunPlcr("lift --model " + (dir / "m.plcr") + " --input " + (dir / "in.csv") +
                                        " --output " + (dir / "o.csv") + " --method plcr:E=0");
  EXPECT_EQ(bad_method.exit_code, 3) << bad_method.output;
}

}  // namespace
}  // namespace plcr
