// The keypoint mapping end to end: a synthetic clip whose BODY_25 keypoints
// sit where a detector puts them (plcr synth --mapping auto) is reconstructed
// closer to its ground truth by plcr video with the mapping (--mapping auto)
// than without it; and plcr mapping learns offsets from such a clip.
#include "skeleton/pose_error.h"
#include "io/mapping_file.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

namespace plcr {
namespace {

// frame -> joints from a CSV with a joint column and x, y, z columns at the given indices.
std::map<int, JointPositions> ReadJoints(const std::string& path, int joint_column, int x_column) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::map<int, JointPositions> out;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) f.push_back(cell);
    const auto joint = JointFromName(f[joint_column]);
    if (!joint) continue;
    JointPositions& j = out.try_emplace(std::stoi(f[0]), JointPositions::Zero()).first->second;
    for (int k = 0; k < 3; ++k) j(k, *joint) = std::stod(f[x_column + k]);
  }
  return out;
}

double MeanError(const std::string& trajectories, const std::string& truth_csv) {
  const auto truth = ReadJoints(truth_csv, 2, 3);             // frame,time_s,joint,x,y,z,u,v
  const auto reconstructed = ReadJoints(trajectories, 3, 4);  // frame,time_s,track,joint,x,y,z,...
  double sum = 0;
  int n = 0;
  for (const auto& [frame, joints] : reconstructed) {
    if (!joints.allFinite() || !truth.count(frame)) continue;
    sum += EvaluatePose(joints, truth.at(frame)).mean_joint;
    ++n;
  }
  EXPECT_GT(n, 30);
  return sum / std::max(n, 1);
}

TEST(MappingPipeline, TheMappingBringsDetectorLikeKeypointsBackToTheJoints) {
  test::TempDir dir;
  const std::string bvh = test::TestData("cmu_02_01_head.bvh");
  auto r = test::RunPlcr("synth --bvh " + bvh + " --stride 1 --frames 40 --noise 0.5 --drop 0 --out " + (dir / "s"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  double error[2];
  int i = 0;
  for (const std::string mapping : {"none", "auto"}) {
    const std::string out = dir / ("v_" + mapping);
    r = test::RunPlcr("video -q --no-video --smooth false -k " + (dir / "s/openpose") + " --mapping " + mapping +
                      " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    error[i++] = MeanError(out + "/trajectories.csv", dir / "s/truth_3d.csv");
  }
  std::cout << "[ info ] mean normalized joint error without the mapping " << error[0] << ", with it " << error[1]
            << "\n";
  EXPECT_LT(error[1], error[0]);

  // Learnt back from the clip: the neck's offset (6 cm down in the bundled
  // BODY_25 mapping) comes out with its sign and roughly its size.
  r = test::RunPlcr("mapping -q -k " + (dir / "s/openpose") + " --rounds 2 --out " + (dir / "m.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const KeypointMappingFile learnt = ReadKeypointMapping(dir / "m.json");
  const KeypointMappingFile bundled = ReadKeypointMapping(BundledMappingPath("body25"));
  EXPECT_EQ(learnt.offsets.layout, "body25");
  const double truth_y = bundled.offsets.offset_in_model[kNeck].y();
  EXPECT_LT(truth_y, -2);
  EXPECT_NEAR(learnt.offsets.offset_in_model[kNeck].y(), truth_y, 0.5 * std::abs(truth_y));
}

// Mean over bones of the std/mean of its length over frames from `from` on.
double BoneLengthVariation(const std::map<int, JointPositions>& frames, int from) {
  double sum = 0;
  for (const Bone& b : Bones()) {
    double s = 0, s2 = 0;
    int n = 0;
    for (const auto& [frame, j] : frames) {
      if (frame < from || !j.allFinite()) continue;
      const double length = (j.col(b.child) - j.col(b.parent)).norm();
      s += length;
      s2 += length * length;
      ++n;
    }
    const double mean = s / n;
    sum += std::sqrt(std::max(s2 / n - mean * mean, 0.0)) / mean;
  }
  return sum / kNumBones;
}

TEST(MappingPipeline, OneBodyPerTrackKeepsTheBoneLengths) {
  test::TempDir dir;
  auto r = test::RunPlcr("synth --bvh " + test::TestData("cmu_02_01_head.bvh") + " --stride 1 --frames 40 --out " +
                         (dir / "s"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  double variation[2];
  for (int on = 0; on < 2; ++on) {
    const std::string out = dir / ("v" + std::to_string(on));
    r = test::RunPlcr("video -q --no-video --smooth false -k " + (dir / "s/openpose") + " --track-body " +
                      (on ? "true" : "false") + " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    variation[on] = BoneLengthVariation(ReadJoints(out + "/trajectories.csv", 3, 4), 10);
  }
  std::cout << "[ info ] bone-length variation after frame 10: " << variation[0] << " without, " << variation[1]
            << " with one body per track\n";
  EXPECT_LT(variation[1], 0.01);
  EXPECT_LT(variation[1], 0.5 * variation[0]);
}

}  // namespace
}  // namespace plcr
