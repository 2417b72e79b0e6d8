// Tests of the BVH writer: write synthetic poses (rigid, and non-rigid with
// every bone scaled by 0.8-1.2, and random bone directions including the
// antiparallel and gimbal-lock cases), read back with our reader (ReadBvh),
// forward kinematics: the root where the input's waist is, and every one of
// the 17 bones pointing where the input's does. NaN frames are filled as
// documented. The writer's skeleton is no built-in rig, so the joints are
// taken by name through a RigTable made here (ExtractJoints).
#include "io/bvh_writer.h"

#include "io/bvh.h"
#include "skeleton/skeleton.h"
#include "skeleton/synthetic.h"
#include "util/error.h"
#include "util/file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../common/test_util.h"

namespace plcr {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The 18 plcr joints by their own names, in centimetres.
RigTable PlcrRig() {
  RigTable rig;
  rig.name = "plcr";
  for (int j = 0; j < kNumJoints; ++j) rig.source[j] = std::string(JointName(j));
  rig.centimetres_per_unit = 1.0;
  return rig;
}

std::array<double, kNumBones> MeanBoneLengths(const std::vector<JointPositions>& poses) {
  std::vector<JointPositions> canonical;
  for (const JointPositions& p : poses) canonical.push_back(ToCanonicalFrame(p));
  return SkeletonNormalizer::Fit(canonical).mean_bone_length();
}

double AngleDegrees(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

// Scales every bone by a random factor in [0.8, 1.2], keeping directions.
JointPositions PerturbBoneLengths(const JointPositions& joints, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> scale(0.8, 1.2);
  JointPositions out = joints;
  for (int j : JointsRootFirst()) {
    const int p = JointParent(j);
    if (p < 0) continue;
    out.col(j) = out.col(p) + scale(rng) * (joints.col(j) - joints.col(p));
  }
  return out;
}

struct Comparison {
  double max_root_error = 0;
  double max_bone_angle = 0;    // degrees
  double max_length_error = 0;  // |FK bone length - bone_lengths|
};

// Writes, reads back, and compares every frame (all frames must be finite).
Comparison RoundTrip(const std::vector<JointPositions>& poses, const std::array<double, kNumBones>& lengths,
                     const std::string& path) {
  WriteBvh(path, poses, lengths, BvhWriteOptions{});
  const BvhMotion motion = ReadBvh(path);
  EXPECT_EQ(motion.frames.size(), poses.size());
  const MotionClip clip = ExtractJoints(motion, PlcrRig(), TPosePolicy::kKeep);
  EXPECT_EQ(clip.joints_in_world.size(), poses.size());
  Comparison c;
  for (size_t f = 0; f < poses.size() && f < clip.joints_in_world.size(); ++f) {
    const JointPositions& in = poses[f];
    const JointPositions& out = clip.joints_in_world[f];
    c.max_root_error = std::max(c.max_root_error, (out.col(kWaist) - in.col(kWaist)).norm());
    for (const Bone& bone : Bones()) {
      const Eigen::Vector3d a = in.col(bone.child) - in.col(bone.parent);
      const Eigen::Vector3d b = out.col(bone.child) - out.col(bone.parent);
      c.max_bone_angle = std::max(c.max_bone_angle, AngleDegrees(a, b));
      c.max_length_error = std::max(c.max_length_error, std::abs(b.norm() - lengths[bone.child - 1]));
    }
  }
  return c;
}

void ExpectExact(const Comparison& c, const std::string& what) {
  EXPECT_LT(c.max_root_error, 1e-3) << what;
  EXPECT_LT(c.max_bone_angle, 1.0) << what;
  EXPECT_LT(c.max_length_error, 1e-3) << what;
  std::cout << "[ info ] " << what << ": max root error " << c.max_root_error << " cm, max bone angle "
            << c.max_bone_angle << " deg, max length error " << c.max_length_error << " cm\n";
}

std::vector<JointPositions> SyntheticClip(int per_family, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<JointPositions> poses;
  int i = 0;
  for (SyntheticFamily family : {SyntheticFamily::kWalk, SyntheticFamily::kJump, SyntheticFamily::kPunch}) {
    for (JointPositions& p : SyntheticMotion(family, per_family, rng)) {
      // Move the root around too.
      const Eigen::Vector3d shift(3.0 * i, 5.0 * std::sin(0.3 * i), -2.0 * i);
      poses.push_back(p.colwise() + shift);
      ++i;
    }
  }
  return poses;
}

TEST(BvhWriter, RoundTripSyntheticMotion) {
  test::TempDir dir;
  const std::vector<JointPositions> poses = SyntheticClip(20, 7);
  ExpectExact(RoundTrip(poses, MeanBoneLengths(poses), dir / "synthetic.bvh"), "synthetic motion");
}

TEST(BvhWriter, RoundTripNonRigidPoses) {
  test::TempDir dir;
  std::mt19937_64 rng(11);
  const std::vector<JointPositions> rigid = SyntheticClip(20, 3);
  std::vector<JointPositions> poses;
  for (const JointPositions& p : rigid) poses.push_back(PerturbBoneLengths(p, rng));
  // The model's mean lengths, not these poses' lengths: the directions must still match.
  ExpectExact(RoundTrip(poses, MeanBoneLengths(rigid), dir / "nonrigid.bvh"), "non-rigid poses");
}

TEST(BvhWriter, RoundTripRandomAndDegenerateDirections) {
  test::TempDir dir;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> length(5.0, 40.0);
  std::vector<JointPositions> poses;
  // Every bone in a random direction.
  for (int f = 0; f < 40; ++f) {
    JointPositions p;
    p.col(kWaist) = Eigen::Vector3d(normal(rng), 90 + normal(rng), normal(rng)) * 10;
    for (int j : JointsRootFirst()) {
      if (JointParent(j) < 0) continue;
      const Eigen::Vector3d d(normal(rng), normal(rng), normal(rng));
      p.col(j) = p.col(JointParent(j)) + length(rng) * d.normalized();
    }
    poses.push_back(p);
  }
  // Every bone along one axis: opposite to its rest direction (+y vs -y: a
  // half turn), and along +-z (a quarter turn about x: Euler gimbal lock).
  const std::vector<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                             Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(),
                                             Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX()};
  for (const Eigen::Vector3d& axis : axes) {
    JointPositions p;
    p.col(kWaist) = Eigen::Vector3d(1, 2, 3);
    for (int j : JointsRootFirst()) {
      if (JointParent(j) < 0) continue;
      p.col(j) = p.col(JointParent(j)) + 10.0 * axis;
    }
    poses.push_back(p);
    // Alternate the axis per bone too, so parents and children disagree.
    JointPositions q;
    q.col(kWaist) = Eigen::Vector3d(-1, 0, 4);
    int k = 0;
    for (int j : JointsRootFirst()) {
      if (JointParent(j) < 0) continue;
      q.col(j) = q.col(JointParent(j)) + 10.0 * (k++ % 2 == 0 ? axis : axes[(k / 2) % axes.size()]);
    }
    poses.push_back(q);
  }
  std::array<double, kNumBones> lengths;
  lengths.fill(10.0);
  ExpectExact(RoundTrip(poses, lengths, dir / "random.bvh"), "random and degenerate directions");
}

TEST(BvhWriter, HierarchyHasThePlcrJoints) {
  const std::vector<JointPositions> poses = SyntheticClip(2, 1);
  const std::array<double, kNumBones> lengths = MeanBoneLengths(poses);
  const std::string text = FormatBvh(poses, lengths, BvhWriteOptions{1.0 / 25});
  const BvhMotion motion = ParseBvh(text, "memory.bvh");
  EXPECT_NEAR(motion.frame_time, 0.04, 1e-12);
  EXPECT_EQ(motion.frames.size(), poses.size());
  // 18 joints + 4 link joints; 6 + 21 * 3 channels.
  EXPECT_EQ(motion.num_channels, 6 + 21 * 3);
  ASSERT_FALSE(motion.joints.empty());
  EXPECT_EQ(motion.joints[0].name, "waist");
  EXPECT_EQ(motion.joints[0].parent, -1);
  EXPECT_EQ(motion.joints[0].channels,
            (std::vector<BvhChannel>{BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition,
                                     BvhChannel::kZrotation, BvhChannel::kXrotation, BvhChannel::kYrotation}));
  const std::vector<BvhChannel> zxy = {BvhChannel::kZrotation, BvhChannel::kXrotation, BvhChannel::kYrotation};
  for (int j = 0; j < kNumJoints; ++j) {
    const int index = motion.FindJoint(std::string(JointName(j)));
    ASSERT_GE(index, 0) << JointName(j);
    if (j != kWaist) {
      EXPECT_EQ(motion.joints[index].channels, zxy) << JointName(j);
      // Offsets: the bone length along the rest direction.
      EXPECT_NEAR(motion.joints[index].offset.norm(), lengths[j - 1], 1e-5) << JointName(j);
      EXPECT_LT((motion.joints[index].offset.normalized() - BvhRestDirection(j)).norm(), 1e-6) << JointName(j);
    }
  }
  for (const char* link : {"waist_to_r_hip", "waist_to_l_hip", "chest_to_r_shoulder", "chest_to_l_shoulder"}) {
    const int index = motion.FindJoint(link);
    ASSERT_GE(index, 0) << link;
    EXPECT_EQ(motion.joints[index].offset.norm(), 0.0) << link;
    EXPECT_EQ(motion.joints[index].channels, zxy) << link;
  }
  EXPECT_EQ(motion.joints[motion.FindJoint("r_hip")].parent, motion.FindJoint("waist_to_r_hip"));
  EXPECT_EQ(motion.joints[motion.FindJoint("l_shoulder")].parent, motion.FindJoint("chest_to_l_shoulder"));
  EXPECT_EQ(motion.joints[motion.FindJoint("spine")].parent, motion.FindJoint("waist"));
  EXPECT_EQ(motion.joints[motion.FindJoint("neck")].parent, motion.FindJoint("chest"));
  int end_sites = 0;
  for (const BvhJoint& joint : motion.joints) end_sites += joint.is_end_site ? 1 : 0;
  EXPECT_EQ(end_sites, 5);
  for (const char* leaf : {"head_top", "r_wrist", "l_wrist", "r_ankle", "l_ankle"})
    EXPECT_GE(motion.FindJoint(std::string(leaf) + "/End Site"), 0) << leaf;
  // The writer's skeleton is not one of the reader's rigs.
  EXPECT_THROW(DetectRig(motion), InputError);
}

TEST(BvhWriter, RestPoseStandsAndIsNoTPose) {
  std::array<double, kNumBones> lengths = MeanBoneLengths(SyntheticClip(2, 1));
  JointPositions nan = JointPositions::Constant(std::numeric_limits<double>::quiet_NaN());
  const BvhMotion motion = ParseBvh(FormatBvh({nan}, lengths, BvhWriteOptions{}), "rest.bvh");
  const JointPositions rest = ExtractJoints(motion, PlcrRig(), TPosePolicy::kKeep).joints_in_world.at(0);
  EXPECT_LT(rest.col(kWaist).norm(), 1e-9) << "rest pose: waist at the origin";
  EXPECT_GT(rest(1, kHeadTop), rest(1, kHead));
  EXPECT_GT(rest(1, kHead), rest(1, kChest));
  EXPECT_LT(rest(1, kRWrist), rest(1, kRShoulder) - lengths[kRElbow - 1]);
  EXPECT_LT(rest(1, kLAnkle), rest(1, kLHip) - lengths[kLKnee - 1]);
  EXPECT_LT(rest(0, kRShoulder), 0.0) << "the subject's right is -x";
  EXPECT_GT(rest(0, kLHip), 0.0);
  EXPECT_FALSE(IsTPose(rest));
}

TEST(BvhWriter, NanFramesAreFilled) {
  const std::vector<JointPositions> good = SyntheticClip(1, 9);  // 3 poses
  const std::array<double, kNumBones> lengths = MeanBoneLengths(good);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  JointPositions all_nan = JointPositions::Constant(nan);
  JointPositions one_nan = good[1];
  one_nan(2, kLWrist) = nan;
  JointPositions one_inf = good[2];
  one_inf(0, kWaist) = std::numeric_limits<double>::infinity();
  //                                   0        1        2        3        4        5        6
  const std::vector<JointPositions> frames = {all_nan, all_nan, good[0], all_nan, good[1], one_nan, one_inf};
  BvhWriteSummary summary;
  const BvhMotion motion = ParseBvh(FormatBvh(frames, lengths, BvhWriteOptions{}, &summary), "nan.bvh");
  EXPECT_EQ(summary.frames, 7);
  EXPECT_EQ(summary.filled_frames, 5);
  EXPECT_EQ(summary.rest_frames, 2);
  ASSERT_EQ(motion.frames.size(), 7u);
  for (double v : motion.frames[0]) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(motion.frames[1], motion.frames[0]);
  EXPECT_EQ(motion.frames[3], motion.frames[2]) << "a failed frame repeats the previous good frame";
  EXPECT_EQ(motion.frames[5], motion.frames[4]);
  EXPECT_EQ(motion.frames[6], motion.frames[4]);
  EXPECT_NE(motion.frames[4], motion.frames[2]);
  const MotionClip clip = ExtractJoints(motion, PlcrRig(), TPosePolicy::kKeep);
  EXPECT_LT((clip.joints_in_world[3].col(kWaist) - good[0].col(kWaist)).norm(), 1e-3);
  EXPECT_LT((clip.joints_in_world[6].col(kWaist) - good[1].col(kWaist)).norm(), 1e-3);
}

int FilesIn(const std::string& dir) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) files += entry.is_regular_file() ? 1 : 0;
  return files;
}

// The streamed BVH (a track's frames as they come, with gaps and a frame
// given twice) writes what FormatBvh writes for the dense frames with the
// gaps non-finite, and leaves only the file.
TEST(BvhStreamWriter, WritesWhatFormatBvhWritesForTheDenseFrames) {
  const std::vector<JointPositions> good = SyntheticClip(7, 4);
  const std::array<double, kNumBones> lengths = MeanBoneLengths(good);
  const JointPositions nan = JointPositions::Constant(std::numeric_limits<double>::quiet_NaN());
  const int num_frames = 10;
  std::vector<JointPositions> dense(num_frames, nan);
  dense[2] = good[0];
  dense[6] = good[1];
  dense[9] = good[2];
  test::TempDir dir;
  const std::string path = dir / "stream.bvh";
  BvhStreamWriter writer(path, lengths, BvhWriteOptions{});
  writer.Add(2, good[3]);
  writer.Add(2, good[0]);  // the same index again replaces it
  writer.Add(3, nan);
  writer.Add(6, good[1]);
  writer.Add(9, good[2]);
  EXPECT_EQ(writer.frames(), 10);
  EXPECT_THROW(writer.Add(8, good[0]), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path)) << "the file appears at Close, complete";
  const BvhWriteSummary written = writer.Close();
  BvhWriteSummary formatted;
  EXPECT_EQ(test::ReadFile(path), FormatBvh(dense, lengths, BvhWriteOptions{}, &formatted));
  EXPECT_EQ(written.frames, 10);
  EXPECT_EQ(written.filled_frames, formatted.filled_frames);
  EXPECT_EQ(written.rest_frames, 2);
  EXPECT_EQ(FilesIn(dir.path()), 1) << "the temporary is removed";
}

// Many frames (the motion lines go through the temporary file many times):
// still byte for byte FormatBvh's text, and the writer's memory does not hold
// them (its buffer is flushed at 16 KiB; a frame's line is about 0.5 KiB).
TEST(BvhStreamWriter, LongStreamThroughTheTemporary) {
  const std::vector<JointPositions> poses = SyntheticClip(700, 11);
  const std::array<double, kNumBones> lengths = MeanBoneLengths(poses);
  test::TempDir dir;
  const std::string path = dir / "long.bvh";
  BvhStreamWriter writer(path, lengths, BvhWriteOptions{1.0 / 25});
  int64_t largest_temporary = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    writer.Add(static_cast<int64_t>(i), poses[i]);
    if (i % 100 == 99) {
      const int64_t size = static_cast<int64_t>(std::filesystem::file_size(PartPath(path)));
      EXPECT_GE(size, largest_temporary);
      largest_temporary = size;
    }
  }
  EXPECT_GT(largest_temporary, 500 * 1000) << "the lines went to the temporary as they came";
  writer.Close();
  EXPECT_EQ(test::ReadFile(path), FormatBvh(poses, lengths, BvhWriteOptions{1.0 / 25}));
  EXPECT_FALSE(std::filesystem::exists(PartPath(path)));
}

TEST(BvhStreamWriter, NothingLeftWithoutCloseAndErrorsNameThePath) {
  const std::vector<JointPositions> poses = SyntheticClip(3, 3);
  const std::array<double, kNumBones> lengths = MeanBoneLengths(poses);
  test::TempDir dir;
  {
    BvhStreamWriter writer(dir / "dropped.bvh", lengths, BvhWriteOptions{});
    for (int i = 0; i < 3; ++i) writer.Add(i, poses[i]);
  }
  EXPECT_EQ(FilesIn(dir.path()), 0) << "destroyed without Close: nothing left";
  // An empty stream is a valid BVH of no frames.
  {
    BvhStreamWriter writer(dir / "empty.bvh", lengths, BvhWriteOptions{});
    EXPECT_EQ(writer.Close().frames, 0);
    EXPECT_TRUE(ParseBvh(test::ReadFile(dir / "empty.bvh"), "empty.bvh").frames.empty());
  }
  const std::string path = (std::filesystem::path(dir / "missing") / "out.bvh").string();
  try {
    BvhStreamWriter writer(path, lengths, BvhWriteOptions{});
    ADD_FAILURE() << "expected OutputError";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(BvhStreamWriter(dir / "x.bvh", lengths, BvhWriteOptions{0.0}), OptionError);
}

TEST(BvhWriter, EmptyMotionReadsBack) {
  const BvhMotion motion =
      ParseBvh(FormatBvh({}, MeanBoneLengths(SyntheticClip(1, 2)), BvhWriteOptions{}), "empty.bvh");
  EXPECT_TRUE(motion.frames.empty());
  EXPECT_EQ(motion.FindJoint("waist"), 0);
}

TEST(BvhWriter, OptionsAndErrors) {
  std::string why;
  EXPECT_TRUE(BvhWriteOptions{}.Check(&why));
  EXPECT_FALSE(BvhWriteOptions{0.0}.Check(&why));
  EXPECT_NE(why.find("frame_time"), std::string::npos) << why;
  EXPECT_FALSE(BvhWriteOptions{std::numeric_limits<double>::quiet_NaN()}.Check(&why));
  const std::vector<JointPositions> poses = SyntheticClip(1, 4);
  std::array<double, kNumBones> lengths = MeanBoneLengths(poses);
  EXPECT_THROW(FormatBvh(poses, lengths, BvhWriteOptions{-1.0}), OptionError);
  std::array<double, kNumBones> bad = lengths;
  bad[3] = 0.0;
  EXPECT_THROW(FormatBvh(poses, bad, BvhWriteOptions{}), std::invalid_argument);

  test::TempDir dir;
  const std::string file = dir / "plain.txt";
  std::ofstream(file) << "x\n";
  const std::string path = file + "/out.bvh";
  try {
    WriteBvh(path, poses, lengths, BvhWriteOptions{});
    ADD_FAILURE() << "expected OutputError";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  // A successful write leaves only the file.
  const std::string ok = dir / "ok.bvh";
  WriteBvh(ok, poses, lengths, BvhWriteOptions{});
  EXPECT_EQ(FilesIn(dir.path()), 2);  // plain.txt and ok.bvh
}

}  // namespace
}  // namespace plcr
