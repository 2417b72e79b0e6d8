// The OpenSim TRC writer (io/trc_writer.h): the header by the format's rules,
// the values back in mm, missing frames as empty cells, nothing left on failure.
#include "io/trc_writer.h"
#include "skeleton/synthetic.h"
#include "util/error.h"
#include "util/file.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> SplitTabs(const std::string& line) {
  std::vector<std::string> cells;
  size_t start = 0;
  for (;;) {
    const size_t tab = line.find('\t', start);
    cells.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) return cells;
    start = tab + 1;
  }
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(TrcWriter, HeaderByTheFormatsRulesAndTheJointsBackInMillimetres) {
  std::mt19937_64 rng(5);
  const std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 40, rng);
  test::TempDir dir;
  const std::string path = dir / "track_3.trc";
  {
    TrcStreamWriter writer(path, TrcWriteOptions{30});
    for (size_t f = 0; f < poses.size(); ++f)
      if (f != 7) writer.Add(static_cast<int64_t>(f), poses[f]);  // frame 7 missing
    EXPECT_EQ(writer.frames(), 40);
    writer.Close();
  }
  EXPECT_EQ(test::ReadFile(path).find(".part"), std::string::npos);
  const std::vector<std::string> lines = Lines(test::ReadFile(path));
  ASSERT_EQ(lines.size(), 6u + 40u);
  EXPECT_EQ(lines[0], "PathFileType\t4\t(X/Y/Z)\ttrack_3.trc");
  EXPECT_EQ(lines[1],
            "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames");
  EXPECT_EQ(lines[2], "30\t30\t40\t18\tmm\t30\t1\t40");
  const std::vector<std::string> names = SplitTabs(lines[3]);
  ASSERT_EQ(names.size(), 2u + 3u * kNumJoints);
  EXPECT_EQ(names[0], "Frame#");
  EXPECT_EQ(names[1], "Time");
  for (int l = 0; l < kNumJoints; ++l) {
    EXPECT_EQ(names[2 + 3 * l], std::string(JointName(l)));
    EXPECT_EQ(names[3 + 3 * l], "");
    EXPECT_EQ(names[4 + 3 * l], "");
  }
  const std::vector<std::string> axes = SplitTabs(lines[4]);
  ASSERT_EQ(axes.size(), 2u + 3u * kNumJoints);
  EXPECT_EQ(axes[2], "X1");
  EXPECT_EQ(axes[3 + 3 * 17], "Y18");
  EXPECT_EQ(lines[5], "");
  for (int f = 0; f < 40; ++f) {
    const std::vector<std::string> row = SplitTabs(lines[6 + f]);
    ASSERT_EQ(row.size(), 2u + 3u * kNumJoints) << f;
    EXPECT_EQ(row[0], std::to_string(f + 1));
    EXPECT_NEAR(std::stod(row[1]), f / 30.0, 1e-6);
    for (int l = 0; l < kNumJoints; ++l)
      for (int k = 0; k < 3; ++k) {
        const std::string& cell = row[2 + 3 * l + k];
        if (f == 7) {
          EXPECT_EQ(cell, "") << "a missing frame's marker";
          continue;
        }
        EXPECT_NEAR(std::stod(cell), 10 * poses[f](k, l), 1e-3) << f << " " << l << " " << k;
      }
  }
}

TEST(TrcWriter, ANonFiniteFrameIsMissingAndBackwardsIsRefused) {
  test::TempDir dir;
  const std::string path = dir / "t.trc";
  TrcStreamWriter writer(path, TrcWriteOptions{25});
  writer.Add(2, JointPositions::Zero());  // frames 0 and 1 before it: missing
  writer.Add(3, JointPositions::Constant(std::nan("")));
  EXPECT_THROW(writer.Add(1, JointPositions::Zero()), std::invalid_argument);
  EXPECT_THROW(writer.Add(3, JointPositions::Zero()), std::invalid_argument);
  writer.Close();
  const std::vector<std::string> lines = Lines(test::ReadFile(path));
  ASSERT_EQ(lines.size(), 6u + 4u);
  EXPECT_EQ(lines[2], "25\t25\t4\t18\tmm\t25\t1\t4");
  EXPECT_EQ(SplitTabs(lines[6])[2], "");
  EXPECT_EQ(SplitTabs(lines[8])[2], "0.000");
  EXPECT_EQ(SplitTabs(lines[9])[2], "");
}

TEST(TrcWriter, DestroyedWithoutCloseLeavesNothingAndBadOptionsAreRefused) {
  test::TempDir dir;
  {
    TrcStreamWriter writer(dir / "t.trc", TrcWriteOptions{25});
    for (int f = 0; f < 2000; ++f) writer.Add(f, JointPositions::Constant(f));  // past the 16 KiB spill
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  EXPECT_THROW(TrcStreamWriter(dir / "u.trc", TrcWriteOptions{0}), OptionError);
  EXPECT_THROW(TrcStreamWriter(dir / "missing/u.trc", TrcWriteOptions{25}), OutputError);
}

}  // namespace
}  // namespace plcr
