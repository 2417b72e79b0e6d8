// Tests of the BVH reader, forward kinematics, rigs and T-pose detection.
// Expected positions are derived by hand in the comments, with
//   Rx(90): (x, y, z) -> (x, -z, y)    Ry(90): (x, y, z) -> (z, y, -x)
//   Rz(90): (x, y, z) -> (-y, x, z)    c30 = cos 30 = 0.8660254, s30 = 0.5
// and global(child) = global(parent) * T(offset + position channels) * R.
#include "io/bvh.h"

#include "util/error.h"
#include "util/file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <sstream>
#include <string>

#include "../common/expect_error.h"
#include "../common/test_util.h"

namespace plcr {
namespace {

const std::string kDataDir = PLCR_TEST_DATA_DIR;
constexpr double kC30 = 0.86602540378443865;  // cos 30 degrees
constexpr double kPi = 3.14159265358979323846;

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string StripCr(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c != '\r') out += c;
  }
  return out;
}

std::string LfToCrlf(const std::string& text) {
  std::string out;
  for (char c : StripCr(text)) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

void ExpectNear(const Eigen::Vector3d& actual, double x, double y, double z, const std::string& what) {
  EXPECT_NEAR(actual.x(), x, 1e-9) << what;
  EXPECT_NEAR(actual.y(), y, 1e-9) << what;
  EXPECT_NEAR(actual.z(), z, 1e-9) << what;
}

Eigen::Vector3d JointAt(const BvhMotion& m, const std::vector<Eigen::Vector3d>& fk, const std::string& name) {
  const int j = m.FindJoint(name);
  EXPECT_GE(j, 0) << "no joint " << name;
  return j >= 0 ? fk[static_cast<size_t>(j)] : Eigen::Vector3d::Constant(NAN);
}

// ---------------------------------------------------------------------------
// Forward kinematics on hand-written fixtures.

TEST(BvhFk, DazLikeFixtureStructure) {
  const BvhMotion m = ReadBvh(kDataDir + "/fk_daz_like.bvh");
  EXPECT_EQ(m.path, kDataDir + "/fk_daz_like.bvh");
  ASSERT_EQ(m.joints.size(), 8u);
  const char* names[] = {"hip",    "abdomen", "rShldr",        "rForeArm", "rForeArm/End Site",
                         "rThigh", "rShin",   "rShin/End Site"};
  const int parents[] = {-1, 0, 1, 2, 3, 0, 5, 6};
  const int first[] = {0, 6, 9, 12, 15, 15, 18, 21};
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(m.joints[i].name, names[i]);
    EXPECT_EQ(m.joints[i].parent, parents[i]) << names[i];
    EXPECT_EQ(m.joints[i].is_end_site, m.joints[i].name.find("End Site") != std::string::npos);
    if (!m.joints[i].is_end_site) {
      EXPECT_EQ(m.joints[i].first_channel, first[i]) << names[i];
    }
  }
  EXPECT_EQ(m.joints[0].channels,
            (std::vector<BvhChannel>{BvhChannel::kXposition, BvhChannel::kYposition, BvhChannel::kZposition,
                                     BvhChannel::kZrotation, BvhChannel::kYrotation, BvhChannel::kXrotation}));
  EXPECT_EQ(m.joints[1].channels,
            (std::vector<BvhChannel>{BvhChannel::kZrotation, BvhChannel::kXrotation, BvhChannel::kYrotation}));
  EXPECT_TRUE(m.joints[4].channels.empty());
  EXPECT_EQ(m.joints[2].offset, Eigen::Vector3d(-5, 20, 1));
  EXPECT_EQ(m.num_channels, 21);
  EXPECT_DOUBLE_EQ(m.frame_time, 0.0083333);
  ASSERT_EQ(m.frames.size(), 3u);
  for (const auto& row : m.frames) EXPECT_EQ(row.size(), 21u);
  EXPECT_EQ(m.frames[1][4], 90.0);
  EXPECT_EQ(m.FindJoint("rShin"), 6);
  EXPECT_EQ(m.FindJoint("nope"), -1);
}

TEST(BvhFk, DazLikeFixturePositions) {
  const BvhMotion m = ReadBvh(kDataDir + "/fk_daz_like.bvh");
  // Frame 0: root translated by (1, 2, 3), no rotation: offsets simply add.
  {
    const auto fk = m.ForwardKinematics(0);
    ASSERT_EQ(fk.size(), 8u);
    ExpectNear(JointAt(m, fk, "hip"), 1, 2, 3, "f0 hip");
    ExpectNear(JointAt(m, fk, "abdomen"), 1, 12, 3, "f0 abdomen");           // + (0, 10, 0)
    ExpectNear(JointAt(m, fk, "rShldr"), -4, 32, 4, "f0 rShldr");            // + (-5, 20, 1)
    ExpectNear(JointAt(m, fk, "rForeArm"), -34, 32, 4, "f0 rForeArm");       // + (-30, 0, 0)
    ExpectNear(JointAt(m, fk, "rForeArm/End Site"), -59, 32, 4, "f0 hand");  // + (-25, 0, 0)
    ExpectNear(JointAt(m, fk, "rThigh"), -9, -3, 5, "f0 rThigh");            // (1,2,3) + (-10, -5, 2)
    ExpectNear(JointAt(m, fk, "rShin"), -9, -43, 5, "f0 rShin");             // + (0, -40, 0)
    ExpectNear(JointAt(m, fk, "rShin/End Site"), -9, -81, 9, "f0 foot");     // + (0, -38, 4)
  }
  // Frame 1: root at (10, 90, -20) with Yrotation 90, R0 = Ry(90): (x,y,z) -> (z,y,-x).
  // rShldr Zrotation 90, rForeArm Yrotation 90, rThigh Xrotation 30, rShin Xrotation -30.
  {
    const auto fk = m.ForwardKinematics(1);
    ExpectNear(JointAt(m, fk, "hip"), 10, 90, -20, "f1 hip");
    // abdomen = t0 + R0 (0,10,0) = (10,90,-20) + (0,10,0)
    ExpectNear(JointAt(m, fk, "abdomen"), 10, 100, -20, "f1 abdomen");
    // rShldr = abdomen + R0 (-5,20,1) = (10,100,-20) + (1,20,5)
    ExpectNear(JointAt(m, fk, "rShldr"), 11, 120, -15, "f1 rShldr");
    // rForeArm = rShldr + R0 Rz(90) (-30,0,0) = rShldr + R0 (0,-30,0) = rShldr + (0,-30,0)
    ExpectNear(JointAt(m, fk, "rForeArm"), 11, 90, -15, "f1 rForeArm");
    // hand = rForeArm + R0 Rz(90) Ry(90) (-25,0,0): Ry90 -> (0,0,25), Rz90 -> (0,0,25), R0 -> (25,0,0)
    ExpectNear(JointAt(m, fk, "rForeArm/End Site"), 36, 90, -15, "f1 hand");
    // rThigh = t0 + R0 (-10,-5,2) = (10,90,-20) + (2,-5,10)
    ExpectNear(JointAt(m, fk, "rThigh"), 12, 85, -10, "f1 rThigh");
    // rShin = rThigh + R0 Rx(30) (0,-40,0): Rx30 -> (0, -40 c30, -20), R0 -> (-20, -40 c30, 0)
    ExpectNear(JointAt(m, fk, "rShin"), -8, 85 - 40 * kC30, -10, "f1 rShin");
    // foot = rShin + R0 Rx(30) Rx(-30) (0,-38,4) = rShin + R0 (0,-38,4) = rShin + (4,-38,0)
    ExpectNear(JointAt(m, fk, "rShin/End Site"), -4, 47 - 40 * kC30, -10, "f1 foot");
  }
  // Frame 2: root at the origin, abdomen Zrotation 30 then Xrotation 90:
  // R1 = Rz(30) Rx(90), and Rz(30) (x,y,z) = (x c30 - y/2, x/2 + y c30, z).
  {
    const auto fk = m.ForwardKinematics(2);
    ExpectNear(JointAt(m, fk, "abdomen"), 0, 10, 0, "f2 abdomen");
    // R1 (-5,20,1): Rx90 -> (-5,-1,20); Rz30 -> (-5 c30 + 0.5, -2.5 - c30, 20)
    ExpectNear(JointAt(m, fk, "rShldr"), -5 * kC30 + 0.5, 10 - 2.5 - kC30, 20, "f2 rShldr");
    // R1 (-30,0,0): Rx90 -> (-30,0,0); Rz30 -> (-30 c30, -15, 0)
    ExpectNear(JointAt(m, fk, "rForeArm"), -35 * kC30 + 0.5, 10 - 17.5 - kC30, 20, "f2 rForeArm");
    // R1 (-25,0,0) -> (-25 c30, -12.5, 0)
    ExpectNear(JointAt(m, fk, "rForeArm/End Site"), -60 * kC30 + 0.5, 10 - 30 - kC30, 20, "f2 hand");
    ExpectNear(JointAt(m, fk, "rThigh"), -10, -5, 2, "f2 rThigh");
    ExpectNear(JointAt(m, fk, "rShin/End Site"), -10, -83, 6, "f2 foot");
  }
}

TEST(BvhFk, AsfLikeFixturePositions) {
  // Tabs, LF, channel order Zrotation Yrotation Xrotation, a non-zero root
  // OFFSET, a zero-offset joint and a non-root joint with position channels.
  const BvhMotion m = ReadBvh(kDataDir + "/fk_asf_like.bvh");
  ASSERT_EQ(m.joints.size(), 8u);
  EXPECT_EQ(m.num_channels, 24);
  EXPECT_EQ(m.joints[5].name, "lowerback");
  EXPECT_EQ(m.joints[5].first_channel, 15);
  EXPECT_EQ(m.joints[7].name, "head/End Site");
  EXPECT_DOUBLE_EQ(m.frame_time, 0.033333);
  ASSERT_EQ(m.frames.size(), 2u);
  // Frame 0: root T = OFFSET (1,2,3) + position (10,20,30) = (11,22,33), R0 = Rz(90): (x,y,z) -> (-y,x,z).
  {
    const auto fk = m.ForwardKinematics(0);
    ExpectNear(JointAt(m, fk, "hip"), 11, 22, 33, "f0 hip");
    ExpectNear(JointAt(m, fk, "lhipjoint"), 11, 22, 33, "f0 lhipjoint");
    // lfemur = hip + R0 (1.5,-1.5,0.5) = hip + (1.5,1.5,0.5)
    ExpectNear(JointAt(m, fk, "lfemur"), 12.5, 23.5, 33.5, "f0 lfemur");
    // ltibia = lfemur + R0 Rx(30) (0,-7,0): Rx30 -> (0,-7 c30,-3.5); R0 -> (7 c30, 0, -3.5)
    ExpectNear(JointAt(m, fk, "ltibia"), 12.5 + 7 * kC30, 23.5, 30, "f0 ltibia");
    // foot = ltibia + R0 Rx(30) Rx(-60) (0,-7,0) = R0 Rx(-30) (0,-7,0): (0,-7 c30, 3.5) -> (7 c30, 0, 3.5)
    ExpectNear(JointAt(m, fk, "ltibia/End Site"), 12.5 + 14 * kC30, 23.5, 33.5, "f0 foot");
    // lowerback: T = OFFSET (0,1,0) + position (0.5,0,0); hip + R0 (0.5,1,0) = hip + (-1,0.5,0)
    ExpectNear(JointAt(m, fk, "lowerback"), 10, 22.5, 33, "f0 lowerback");
    // R5 = R0 Rx(90) Ry(0) Rz(90) (order X Y Z). head = lowerback + R5 (0,4,0):
    // Rz90 -> (-4,0,0); Rx90 -> (-4,0,0); R0 -> (0,-4,0)
    ExpectNear(JointAt(m, fk, "head"), 10, 18.5, 33, "f0 head");
    // end = head + R5 (0,2,1): Rz90 -> (-2,0,1); Rx90 -> (-2,-1,0); R0 -> (1,-2,0)
    ExpectNear(JointAt(m, fk, "head/End Site"), 11, 16.5, 33, "f0 head top");
  }
  // Frame 1: all zero: only the offsets, from the root OFFSET (1,2,3).
  {
    const auto fk = m.ForwardKinematics(1);
    ExpectNear(JointAt(m, fk, "hip"), 1, 2, 3, "f1 hip");
    ExpectNear(JointAt(m, fk, "lfemur"), 2.5, 0.5, 3.5, "f1 lfemur");
    ExpectNear(JointAt(m, fk, "ltibia"), 2.5, -6.5, 3.5, "f1 ltibia");
    ExpectNear(JointAt(m, fk, "ltibia/End Site"), 2.5, -13.5, 3.5, "f1 foot");
    ExpectNear(JointAt(m, fk, "lowerback"), 1, 3, 3, "f1 lowerback");
    ExpectNear(JointAt(m, fk, "head"), 1, 7, 3, "f1 head");
    ExpectNear(JointAt(m, fk, "head/End Site"), 1, 9, 4, "f1 head top");
  }
}

// ---------------------------------------------------------------------------
// Channel orders: Xrotation 90, Yrotation -90, Zrotation 180 applied to the
// End Site offset v = (1,2,3), listed in three orders (values in file order).
//   Ry(-90): (x,y,z) -> (-z,y,x)   Rz(180): (x,y,z) -> (-x,-y,z)
//   ZXY: Rz Rx Ry v: Ry -> (-3,2,1), Rx -> (-3,-1,2), Rz -> (3,1,2)
//   XYZ: Rx Ry Rz v: Rz -> (-1,-2,3), Ry -> (-3,-2,-1), Rx -> (-3,1,-2)
//   ZYX: Rz Ry Rx v: Rx -> (1,-3,2), Ry -> (-2,-3,1), Rz -> (2,3,1)
std::string OneJointBvh(const std::string& channels, const std::string& values) {
  return "HIERARCHY\nROOT j\n{\n OFFSET 0 0 0\n CHANNELS 3 " + channels +
         "\n End Site\n {\n  OFFSET 1 2 3\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n" + values + "\n";
}

TEST(BvhChannels, RotationOrderMatters) {
  struct Case {
    const char* channels;
    const char* values;
    Eigen::Vector3d expected;
  };
  const Case cases[] = {
      {"Zrotation Xrotation Yrotation", "180 90 -90", {3, 1, 2}},
      {"Xrotation Yrotation Zrotation", "90 -90 180", {-3, 1, -2}},
      {"Zrotation Yrotation Xrotation", "180 -90 90", {2, 3, 1}},
  };
  for (const Case& c : cases) {
    const BvhMotion m = ParseBvh(OneJointBvh(c.channels, c.values), "order.bvh");
    const auto fk = m.ForwardKinematics(0);
    ASSERT_EQ(fk.size(), 2u);
    ExpectNear(fk[0], 0, 0, 0, c.channels);
    ExpectNear(fk[1], c.expected.x(), c.expected.y(), c.expected.z(), c.channels);
  }
}

TEST(BvhChannels, SingleAxisRightHanded) {
  // Xrotation 90 maps y to z; Yrotation 90 maps z to x; Zrotation 90 maps x to y.
  const BvhMotion mx = ParseBvh(OneJointBvh("Xrotation Yrotation Zrotation", "90 0 0"), "x.bvh");
  ExpectNear(mx.ForwardKinematics(0)[1], 1, -3, 2, "Rx90 (1,2,3)");
  const BvhMotion my = ParseBvh(OneJointBvh("Xrotation Yrotation Zrotation", "0 90 0"), "y.bvh");
  ExpectNear(my.ForwardKinematics(0)[1], 3, 2, -1, "Ry90 (1,2,3)");
  const BvhMotion mz = ParseBvh(OneJointBvh("Xrotation Yrotation Zrotation", "0 0 90"), "z.bvh");
  ExpectNear(mz.ForwardKinematics(0)[1], -2, 1, 3, "Rz90 (1,2,3)");
}

// ---------------------------------------------------------------------------
// Line endings.

void ExpectSameMotion(const BvhMotion& a, const BvhMotion& b) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_EQ(a.joints[i].name, b.joints[i].name);
    EXPECT_EQ(a.joints[i].parent, b.joints[i].parent);
    EXPECT_EQ(a.joints[i].offset, b.joints[i].offset);
    EXPECT_EQ(a.joints[i].channels, b.joints[i].channels);
    EXPECT_EQ(a.joints[i].first_channel, b.joints[i].first_channel);
  }
  EXPECT_EQ(a.num_channels, b.num_channels);
  EXPECT_EQ(a.frame_time, b.frame_time);
  EXPECT_EQ(a.frames, b.frames);
  ASSERT_FALSE(a.frames.empty());
  const int last = static_cast<int>(a.frames.size()) - 1;
  EXPECT_EQ(a.ForwardKinematics(last), b.ForwardKinematics(last));
}

TEST(BvhLineEndings, CrlfAndLfGiveIdenticalResults) {
  for (const char* name : {"fk_daz_like.bvh", "fk_asf_like.bvh", "cmu_02_01_head.bvh", "cmu_16_01_head.bvh"}) {
    SCOPED_TRACE(name);
    const std::string text = ReadText(kDataDir + "/" + name);
    const BvhMotion original = ParseBvh(text, name);
    const BvhMotion lf = ParseBvh(StripCr(text), name);
    const BvhMotion crlf = ParseBvh(LfToCrlf(text), name);
    ExpectSameMotion(original, lf);
    ExpectSameMotion(original, crlf);
  }
  // The fixtures really differ in their line endings.
  EXPECT_NE(ReadText(kDataDir + "/fk_daz_like.bvh").find("\r\n"), std::string::npos);
  EXPECT_EQ(ReadText(kDataDir + "/fk_asf_like.bvh").find('\r'), std::string::npos);
}

TEST(BvhLineEndings, AnyWhitespaceBetweenTokens) {
  // The whole hierarchy on few lines, tabs and repeated spaces, blank lines,
  // a '+' sign and exponents in the rows, no final newline.
  const std::string text =
      "HIERARCHY ROOT j { OFFSET\t0 0  0 CHANNELS 3\tZrotation Xrotation Yrotation\n"
      "End Site { OFFSET 1 2 3 } }\n\nMOTION Frames:\t2\nFrame Time:\t0.01\n"
      "  180\t90  -90  \n\n+1.8e2 9e1 -0.9E+2";
  const BvhMotion m = ParseBvh(text, "ws.bvh");
  ASSERT_EQ(m.frames.size(), 2u);
  EXPECT_EQ(m.frames[0], m.frames[1]);
  ExpectNear(m.ForwardKinematics(1)[1], 3, 1, 2, "ZXY as in RotationOrderMatters");
}

// ---------------------------------------------------------------------------
// Errors: the message names the file, the line and what was expected.

void ExpectError(const std::string& text, const std::string& path, std::initializer_list<std::string> parts) {
  test::ExpectError([&] { ParseBvh(text, path); }, parts, text);
}

// A valid two-joint file with 4 channels; lines numbered on the right.
const std::string kGoodHeader =
    "HIERARCHY\n"                                   // 1
    "ROOT hip\n"                                    // 2
    "{\n"                                           // 3
    "  OFFSET 0 0 0\n"                              // 4
    "  CHANNELS 3 Xposition Yposition Zposition\n"  // 5
    "  JOINT knee\n"                                // 6
    "  {\n"                                         // 7
    "    OFFSET 0 -1 0\n"                           // 8
    "    CHANNELS 1 Xrotation\n"                    // 9
    "    End Site\n"                                // 10
    "    {\n"                                       // 11
    "      OFFSET 0 -1 0\n"                         // 12
    "    }\n"                                       // 13
    "  }\n"                                         // 14
    "}\n";                                          // 15
const std::string kGoodMotion =
    "MOTION\n"            // 16
    "Frames: 2\n"         // 17
    "Frame Time: 0.01\n"  // 18
    "1 2 3 4\n"           // 19
    "5 6 7 8\n";          // 20

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(BvhErrors, GoodBaseParses) {
  const BvhMotion m = ParseBvh(kGoodHeader + kGoodMotion, "good.bvh");
  EXPECT_EQ(m.num_channels, 4);
  ASSERT_EQ(m.frames.size(), 2u);
  EXPECT_EQ(m.frames[1], (std::vector<double>{5, 6, 7, 8}));
}

TEST(BvhErrors, Hierarchy) {
  const std::string good = kGoodHeader + kGoodMotion;
  ExpectError(good.substr(good.find("ROOT")), "a.bvh", {"a.bvh:1:", "expected 'HIERARCHY'", "'ROOT'"});
  ExpectError(Replace(good, "ROOT hip", "JOINT hip"), "b.bvh", {"b.bvh:2:", "expected 'ROOT'", "'JOINT'"});
  ExpectError("", "empty.bvh", {"empty.bvh:1:", "expected 'HIERARCHY'", "end of the file"});
  // One '}' missing: MOTION comes while the root is still open.
  ExpectError(Replace(good, "    }\n  }\n}\n", "    }\n  }\n"), "c.bvh",
              {"c.bvh:15:", "unbalanced braces", "expected '}' closing joint 'hip' (opened at line 3)", "'MOTION'"});
  // One '}' too many.
  ExpectError(Replace(good, "  }\n}\n", "  }\n}\n}\n"), "d.bvh", {"d.bvh:16:", "unbalanced braces"});
  // The hierarchy ends before its braces do.
  ExpectError(kGoodHeader.substr(0, kGoodHeader.find("  }\n}")), "e.bvh",
              {"e.bvh:13:", "unbalanced braces", "joint 'knee' (opened at line 7)", "end of the file"});
  ExpectError(Replace(good, "CHANNELS 3 Xposition Yposition Zposition", "CHANNELS 3 Xposition Yposition"), "f.bvh",
              {"f.bvh:5:", "CHANNELS in joint 'hip' says 3 but lists 2"});
  ExpectError(Replace(good, "CHANNELS 1 Xrotation", "CHANNELS 1 Xrotation Yrotation"), "f2.bvh",
              {"f2.bvh:9:", "says 1 but lists more"});
  ExpectError(Replace(good, "CHANNELS 1 Xrotation", "CHANNELS 1 Wrotation"), "g.bvh",
              {"g.bvh:9:", "unknown channel name 'Wrotation'", "expected one of Xposition"});
  ExpectError(Replace(good, "CHANNELS 1 Xrotation", "CHANNELS one Xrotation"), "h.bvh",
              {"h.bvh:9:", "expected the number of channels", "'one'"});
  ExpectError(Replace(good, "OFFSET 0 -1 0\n    CHANNELS", "OFFSET 0 -l 0\n    CHANNELS"), "i.bvh",
              {"i.bvh:8:", "expected a number (OFFSET y of joint 'knee'), got '-l'"});
  ExpectError(Replace(good, "OFFSET 0 0 0", "OFFSET 0 nan 0"), "i2.bvh", {"i2.bvh:4:", "finite", "'nan'"});
  ExpectError(Replace(good, "End Site", "End Sight"), "j.bvh", {"j.bvh:10:", "expected 'Site' after 'End'"});
  ExpectError(Replace(good, "  JOINT knee", "  JOINTS knee"), "k.bvh",
              {"k.bvh:6:", "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'hip'", "'JOINTS'"});
}

TEST(BvhErrors, MotionHeader) {
  const std::string good = kGoodHeader + kGoodMotion;
  ExpectError(kGoodHeader, "a.bvh", {"a.bvh:15:", "expected 'MOTION'", "end of the file"});
  ExpectError(Replace(good, "MOTION", "MOTON"), "b.bvh", {"b.bvh:16:", "expected 'MOTION'", "'MOTON'"});
  // The example of the spec.
  ExpectError(Replace(good, "Frames:", "Frams:"), "02_01.bvh",
              {"02_01.bvh:17: expected 'Frames:' followed by a count, got 'Frams:'"});
  ExpectError(Replace(good, "Frames: 2", "Frames: two"), "c.bvh",
              {"c.bvh:17:", "expected 'Frames:' followed by a count", "'Frames: two'"});
  ExpectError(Replace(good, "Frame Time: 0.01\n", ""), "d.bvh", {"d.bvh:18:", "expected 'Frame Time:'", "got '1'"});
  ExpectError(kGoodHeader + "MOTION\nFrames: 2\n", "e.bvh", {"e.bvh:17:", "expected 'Frame Time:'"});
  ExpectError(Replace(good, "Frame Time: 0.01", "Frame Time: fast"), "f.bvh",
              {"f.bvh:18:", "positive number of seconds", "'fast'"});
}

TEST(BvhErrors, FrameRows) {
  const std::string good = kGoodHeader + kGoodMotion;
  ExpectError(Replace(good, "5 6 7 8", "5 6 7"), "x.bvh",
              {"x.bvh:20: frame 1 has 3 values, expected 4 (CHANNELS total)"});
  ExpectError(Replace(good, "1 2 3 4", "1 2 3 4 5"), "x.bvh",
              {"x.bvh:19: frame 0 has 5 values, expected 4 (CHANNELS total)"});
  ExpectError(Replace(good, "5 6 7 8\n", ""), "y.bvh", {"y.bvh:19:", "expected 2 frame rows", "found 1"});
  ExpectError(Replace(good, "Frames: 2", "Frames: 3"), "y.bvh", {"y.bvh:20:", "found 2"});
  ExpectError(Replace(good, "Frames: 2", "Frames: 1"), "z.bvh", {"z.bvh:20:", "expected no more frame rows"});
  ExpectError(Replace(good, "5 6 7 8", "5 6 nan 8"), "n.bvh",
              {"n.bvh:20:", "frame 1, value 3 (joint 'hip' Zposition)", "expected a finite number, got 'nan'"});
  ExpectError(Replace(good, "5 6 7 8", "5 6 7 -inf"), "n.bvh",
              {"n.bvh:20:", "joint 'knee' Xrotation", "finite", "'-inf'"});
  ExpectError(Replace(good, "1 2 3 4", "1 2,5 3 4"), "m.bvh", {"m.bvh:19:", "expected a number, got '2,5'"});
  ExpectError(Replace(good, "1 2 3 4", "1 2 3 4e999"), "o.bvh", {"o.bvh:19:", "range", "'4e999'"});
  // CRLF does not change the line numbers.
  ExpectError(LfToCrlf(Replace(good, "5 6 7 8", "5 6 7")), "crlf.bvh", {"crlf.bvh:20: frame 1 has 3 values"});
}

TEST(BvhErrors, TruncatedOrCorruptedFilesOnlyThrowInputError) {
  // Every prefix, and every one-byte replacement or deletion, of a valid file
  // either parses or throws InputError (never another exception or a crash).
  const std::string text = ReadText(kDataDir + "/fk_asf_like.bvh");
  int parsed = 0, rejected = 0;
  auto attempt = [&](const std::string& broken) {
    try {
      const BvhMotion m = ParseBvh(broken, "broken.bvh");
      for (size_t f = 0; f < m.frames.size(); ++f) {
        ASSERT_EQ(m.frames[f].size(), static_cast<size_t>(m.num_channels));
        m.ForwardKinematics(static_cast<int>(f));
      }
      ++parsed;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("broken.bvh", 0), 0u) << e.what();
      ++rejected;
    }
  };
  for (size_t n = 0; n < text.size(); ++n) attempt(text.substr(0, n));
  for (size_t i = 0; i < text.size(); ++i) {
    for (char c : {'x', '}', '\n', '9'}) {
      std::string broken = text;
      broken[i] = c;
      attempt(broken);
    }
    attempt(text.substr(0, i) + text.substr(i + 1));
  }
  EXPECT_GT(parsed, 0);
  EXPECT_GT(rejected, 0);
}

TEST(BvhErrors, ReadBvhMissingFile) {
  try {
    ReadBvh(kDataDir + "/no_such_file.bvh");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_file.bvh"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------
// Rigs.

TEST(BvhRig, BuiltinTables) {
  const auto& rigs = BuiltinRigs();
  ASSERT_EQ(rigs.size(), 4u);
  EXPECT_EQ(rigs[0].name, "daz");
  EXPECT_EQ(rigs[1].name, "cmu-asf");
  EXPECT_EQ(rigs[2].name, "motionbuilder");
  EXPECT_EQ(rigs[3].name, "h36m");
  EXPECT_FALSE(rigs[3].leading_tpose);
  EXPECT_DOUBLE_EQ(rigs[0].centimetres_per_unit, 1.0);
  EXPECT_NEAR(rigs[1].centimetres_per_unit, 5.6444444, 1e-6);
  EXPECT_DOUBLE_EQ(rigs[2].centimetres_per_unit, 1.0);
  EXPECT_EQ(rigs[0].source[kHeadTop], "leftEye+rightEye");
  EXPECT_EQ(rigs[1].source[kHeadTop], "head/End Site");
  EXPECT_EQ(rigs[2].source[kLElbow], "LeftForeArm");
  EXPECT_EQ(rigs[1].source[kRKnee], "rtibia");
}

// Checks that hold for any standing human in centimetres, y up.
void ExpectHumanGeometry(const JointPositions& j, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_GT(j(1, kHead), j(1, kWaist) + 30);
  EXPECT_GT(j(1, kHeadTop), j(1, kNeck));
  EXPECT_GT(j(1, kChest), j(1, kWaist));
  EXPECT_NEAR(j(1, kRHip), j(1, kWaist), 15);
  EXPECT_NEAR(j(1, kLHip), j(1, kWaist), 15);
  EXPECT_LT(j(1, kRAnkle), j(1, kRKnee));
  EXPECT_LT(j(1, kLAnkle), j(1, kLKnee));
  const double r_femur = (j.col(kRKnee) - j.col(kRHip)).norm();
  const double l_femur = (j.col(kLKnee) - j.col(kLHip)).norm();
  EXPECT_GT(r_femur, 30);
  EXPECT_LT(r_femur, 55);
  EXPECT_GT(l_femur, 30);
  EXPECT_LT(l_femur, 55);
  const double hip_width = (j.col(kLHip) - j.col(kRHip)).norm();
  EXPECT_GT(hip_width, 10);
  EXPECT_LT(hip_width, 40);
}

TEST(BvhRig, RealFixturesMapToTheirRigs) {
  const BvhMotion daz = ReadBvh(kDataDir + "/cmu_02_01_head.bvh");
  EXPECT_EQ(daz.num_channels, 132);
  EXPECT_EQ(daz.frames.size(), 41u);
  EXPECT_DOUBLE_EQ(daz.frame_time, 0.00833333);
  EXPECT_EQ(DetectRig(daz).name, "daz");
  const MotionClip daz_clip = ExtractJoints(daz, DetectRig(daz));
  EXPECT_EQ(daz_clip.rig, "daz");
  ASSERT_EQ(daz_clip.joints_in_world.size(), 40u);
  for (size_t f = 0; f < daz_clip.joints_in_world.size(); f += 13) {
    ExpectHumanGeometry(daz_clip.joints_in_world[f], "02_01 frame " + std::to_string(f));
  }

  const BvhMotion asf = ReadBvh(kDataDir + "/cmu_16_01_head.bvh");
  EXPECT_EQ(asf.num_channels, 96);
  EXPECT_EQ(asf.frames.size(), 40u);
  EXPECT_DOUBLE_EQ(asf.frame_time, 0.033333);
  EXPECT_EQ(DetectRig(asf).name, "cmu-asf");
  const MotionClip asf_clip = ExtractJoints(asf, DetectRig(asf));
  EXPECT_EQ(asf_clip.rig, "cmu-asf");
  ASSERT_EQ(asf_clip.joints_in_world.size(), 40u);
  for (size_t f = 0; f < asf_clip.joints_in_world.size(); f += 13) {
    ExpectHumanGeometry(asf_clip.joints_in_world[f], "16_01 frame " + std::to_string(f));
  }
}

TEST(BvhRig, ExtractMapsSourcesAndScales) {
  const BvhMotion asf = ReadBvh(kDataDir + "/cmu_16_01_head.bvh");
  const RigTable& rig = DetectRig(asf);
  const MotionClip clip = ExtractJoints(asf, rig, TPosePolicy::kKeep);
  const auto fk = asf.ForwardKinematics(5);
  const double k = 2.54 / 0.45;
  for (int l = 0; l < kNumJoints; ++l) {
    const Eigen::Vector3d expected = fk[static_cast<size_t>(asf.FindJoint(rig.source[l]))] * k;
    EXPECT_NEAR((clip.joints_in_world[5].col(l) - expected).norm(), 0.0, 1e-9) << rig.source[l];
  }
  // "a+b" is the midpoint: the Daz head top between the eyes.
  const BvhMotion daz = ReadBvh(kDataDir + "/cmu_02_01_head.bvh");
  const MotionClip daz_clip = ExtractJoints(daz, DetectRig(daz), TPosePolicy::kKeep);
  const auto dfk = daz.ForwardKinematics(7);
  const Eigen::Vector3d mid =
      0.5 * (dfk[static_cast<size_t>(daz.FindJoint("leftEye"))] + dfk[static_cast<size_t>(daz.FindJoint("rightEye"))]);
  EXPECT_NEAR((daz_clip.joints_in_world[7].col(kHeadTop) - mid).norm(), 0.0, 1e-9);
  EXPECT_NEAR((daz_clip.joints_in_world[7].col(kRWrist) - dfk[static_cast<size_t>(daz.FindJoint("rHand"))]).norm(), 0.0,
              1e-9);
}

// Human3.6M (h36m-bvh/): two frames of S1 sitting_1 (source frames 0 and 300;
// Human3.6M's research-only license, as the shared set). The expected
// positions were computed by an independent forward kinematics (Python, from
// the file's OFFSETs and ZXY channels), and checked by hand: the bone lengths
// are the file's offsets (hip-knee 44.29, knee-ankle 45.42 cm), frame 0 stands
// (ankles 85 cm below the hips), frame 300 reclines with the legs stretched out.
TEST(BvhRig, Human36mRigGivesThe18JointsOfAHandCheckedFrame) {
  const BvhMotion motion = ReadBvh(kDataDir + "/h36m_s1_sitting_1_2frames.bvh");
  EXPECT_EQ(DetectRig(motion).name, "h36m");
  const MotionClip clip = LoadMotionClip(motion.path);
  EXPECT_EQ(clip.rig, "h36m");
  EXPECT_FALSE(clip.dropped_tpose);  // the arms-up rest pose is never a T-pose frame
  ASSERT_EQ(clip.joints_in_world.size(), 2u);
  const double expected[2][kNumJoints][3] = {{{0.606, -3.034, -10.504},
                                              {-1.539, 19.797, -14.895},
                                              {-1.940, 28.366, -17.082},
                                              {-2.704, 44.680, -21.247},
                                              {-7.504, 55.614, -19.214},
                                              {-4.053, 61.221, -28.643},
                                              {-15.512, 36.744, -20.207},
                                              {-21.386, 12.872, -7.038},
                                              {-15.647, 0.028, 13.838},
                                              {10.468, 38.555, -17.112},
                                              {17.062, 17.157, -0.487},
                                              {11.016, 3.411, 19.717},
                                              {-12.687, -2.810, -10.608},
                                              {-6.285, -43.413, 5.885},
                                              {-2.027, -88.192, 12.188},
                                              {13.898, -3.258, -10.401},
                                              {12.081, -43.337, 8.358},
                                              {14.893, -88.179, 15.018}},
                                             {{4.998, -39.669, -37.745},
                                              {4.300, -31.866, -59.740},
                                              {4.518, -24.822, -65.100},
                                              {4.932, -11.414, -75.303},
                                              {1.204, -1.099, -70.161},
                                              {1.810, 3.455, -80.703},
                                              {-9.036, -16.677, -73.006},
                                              {-31.994, -1.608, -68.140},
                                              {-12.692, 1.281, -84.038},
                                              {18.632, -16.000, -70.898},
                                              {36.289, 4.801, -65.126},
                                              {17.952, 4.683, -82.373},
                                              {-8.293, -39.803, -38.026},
                                              {0.212, -39.059, 5.433},
                                              {6.546, -43.647, 50.175},
                                              {18.289, -39.535, -37.464},
                                              {11.078, -32.385, 5.645},
                                              {4.782, -36.767, 50.414}}};
  for (int f = 0; f < 2; ++f)
    for (int l = 0; l < kNumJoints; ++l)
      EXPECT_NEAR(
          (clip.joints_in_world[f].col(l) - Eigen::Vector3d(expected[f][l][0], expected[f][l][1], expected[f][l][2]))
              .norm(),
          0.0, 2e-3)
          << "frame " << f << " " << JointName(l);
  ExpectHumanGeometry(clip.joints_in_world[0], "S1 sitting_1 frame 0");
  for (int f = 0; f < 2; ++f) {
    const JointPositions& j = clip.joints_in_world[f];
    EXPECT_NEAR((j.col(kRKnee) - j.col(kRHip)).norm(), 44.28946, 1e-3);
    EXPECT_NEAR((j.col(kRAnkle) - j.col(kRKnee)).norm(), 45.42064, 1e-3);
    EXPECT_NEAR((j.col(kNeck) - j.col(kSpine)).norm(), 25.70777, 1e-3);  // Spine1 -> Neck
  }
}

// The h36m chest sits on the Spine1-Neck bone at the daz rig's fraction of
// its spine-neck distance, measured here on the daz fixture.
TEST(BvhRig, Human36mChestIsOnTheSpineNeckBoneAtTheDazFraction) {
  const MotionClip daz = LoadMotionClip(kDataDir + "/cmu_02_01_head.bvh");
  const JointPositions& d = daz.joints_in_world.front();
  const double daz_fraction = (d.col(kChest) - d.col(kSpine)).norm() /
                              ((d.col(kChest) - d.col(kSpine)).norm() + (d.col(kNeck) - d.col(kChest)).norm());
  const MotionClip h36m = LoadMotionClip(kDataDir + "/h36m_s1_sitting_1_2frames.bvh");
  for (const JointPositions& j : h36m.joints_in_world) {
    const Eigen::Vector3d along = j.col(kNeck) - j.col(kSpine);
    const Eigen::Vector3d to_chest = j.col(kChest) - j.col(kSpine);
    EXPECT_NEAR(to_chest.cross(along).norm() / along.norm(), 0.0, 1e-9);  // on the segment
    EXPECT_NEAR(to_chest.dot(along) / along.squaredNorm(), daz_fraction, 2e-4);
  }
}

TEST(BvhRig, WeightedSourcesArePointsOnTheSegment) {
  RigTable rig = DetectRig(ReadBvh(kDataDir + "/cmu_02_01_head.bvh"));
  rig.source[kChest] = "abdomen*0.25+neck*0.75";
  const BvhMotion daz = ReadBvh(kDataDir + "/cmu_02_01_head.bvh");
  const MotionClip clip = ExtractJoints(daz, rig, TPosePolicy::kKeep);
  const auto fk = daz.ForwardKinematics(3);
  const Eigen::Vector3d expected =
      0.25 * fk[static_cast<size_t>(daz.FindJoint("abdomen"))] + 0.75 * fk[static_cast<size_t>(daz.FindJoint("neck"))];
  EXPECT_NEAR((clip.joints_in_world[3].col(kChest) - expected).norm(), 0.0, 1e-9);
}

TEST(BvhRig, ChannelValuesThatOverflowThePositionsAreRefused) {
  // A finite but huge root translation in the third frame row: the joints
  // (in cm) overflow to inf, which must not reach training.
  std::string text = ReadFileToString(kDataDir + "/cmu_16_01_head.bvh");
  size_t row = text.find("Frame Time:");
  ASSERT_NE(row, std::string::npos);
  for (int r = 0; r < 3; ++r) row = text.find('\n', row) + 1;
  const size_t end = text.find_first_of(" \t", row);
  text.replace(row, end - row, "1e308");
  const BvhMotion motion = ParseBvh(text, "huge.bvh");
  try {
    ExtractJoints(motion, DetectRig(motion), TPosePolicy::kKeep);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.bvh"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("frame 2: joint 'waist' is not finite"), std::string::npos) << e.what();
  }
}

TEST(BvhRig, MotionBuilderNamesAreDetected) {
  // A minimal MotionBuilder-style rig: every source of the table, chained.
  const char* names[] = {"Hips",         "Spine",     "Spine1",    "Neck1",       "Head",     "RightArm",
                         "RightForeArm", "RightHand", "LeftArm",   "LeftForeArm", "LeftHand", "RightUpLeg",
                         "RightLeg",     "RightFoot", "LeftUpLeg", "LeftLeg",     "LeftFoot"};
  std::string text = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 1 Yrotation\n";
  for (size_t i = 1; i < std::size(names); ++i) {
    text += std::string("JOINT ") + names[i] + "\n{\nOFFSET 0 1 0\n";
    if (std::string(names[i]) == "Head") text += "End Site\n{\nOFFSET 0 3 0\n}\n";
    text += "}\n";
  }
  text += "}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0\n";
  const BvhMotion m = ParseBvh(text, "mb.bvh");
  EXPECT_EQ(DetectRig(m).name, "motionbuilder");
  const MotionClip clip = ExtractJoints(m, DetectRig(m));
  ASSERT_EQ(clip.joints_in_world.size(), 1u);
  // Head is at y = 1 (its offset from Hips), its End Site 3 above.
  EXPECT_NEAR(clip.joints_in_world[0](1, kHeadTop), 4.0, 1e-12);
  EXPECT_NEAR(clip.joints_in_world[0](1, kRWrist), 1.0, 1e-12);
}

TEST(BvhRig, UnknownRigListsMissingJoints) {
  const BvhMotion m = ReadBvh(kDataDir + "/fk_asf_like.bvh");
  try {
    DetectRig(m);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("fk_asf_like.bvh"), std::string::npos) << what;
    EXPECT_NE(what.find("'cmu-asf'"), std::string::npos) << what;  // closest: has hip, lfemur, ltibia, head
    EXPECT_NE(what.find("upperback"), std::string::npos) << what;
    EXPECT_NE(what.find("rhumerus"), std::string::npos) << what;
    EXPECT_EQ(what.find("lfemur,"), std::string::npos) << what;  // present, so not listed
  }
  // ExtractJoints with a rig that does not fit names the missing joint too.
  try {
    ExtractJoints(m, BuiltinRigs()[0]);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("abdomen"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------
// T-pose.

JointPositions SyntheticTPose() {
  JointPositions j = JointPositions::Zero();
  auto set = [&](int joint, double x, double y, double z) { j.col(joint) = Eigen::Vector3d(x, y, z); };
  // Subject faces +z, its left is +x.
  set(kWaist, 0, 100, 0);
  set(kSpine, 0, 115, 0);
  set(kChest, 0, 130, 0);
  set(kNeck, 0, 150, 0);
  set(kHead, 0, 160, 0);
  set(kHeadTop, 0, 175, 0);
  set(kRShoulder, -18, 145, 0);
  set(kRElbow, -46, 145, 0);
  set(kRWrist, -72, 145, 0);
  set(kLShoulder, 18, 145, 0);
  set(kLElbow, 46, 145, 0);
  set(kLWrist, 72, 145, 0);
  set(kRHip, -10, 95, 0);
  set(kRKnee, -10, 50, 0);
  set(kRAnkle, -10, 8, 0);
  set(kLHip, 10, 95, 0);
  set(kLKnee, 10, 50, 0);
  set(kLAnkle, 10, 8, 0);
  return j;
}

TEST(BvhTPose, IsTPoseGeometry) {
  JointPositions t = SyntheticTPose();
  EXPECT_TRUE(IsTPose(t));
  // Arms 15 degrees up, still a T-pose; 30 degrees is not.
  JointPositions up15 = t;
  up15(1, kLElbow) += 28 * std::tan(15 * kPi / 180);
  up15(1, kLWrist) += 54 * std::tan(15 * kPi / 180);
  EXPECT_TRUE(IsTPose(up15));
  JointPositions up30 = t;
  up30(1, kLElbow) += 28 * std::tan(30 * kPi / 180);
  up30(1, kLWrist) += 54 * std::tan(30 * kPi / 180);
  EXPECT_FALSE(IsTPose(up30));
  // Right arm hanging down.
  JointPositions down = t;
  down.col(kRElbow) = Eigen::Vector3d(-18, 117, 0);
  down.col(kRWrist) = Eigen::Vector3d(-18, 91, 0);
  EXPECT_FALSE(IsTPose(down));
  // Upper arm horizontal, forearm bent forward 90 degrees (horizontal too).
  JointPositions bent = t;
  bent.col(kLWrist) = Eigen::Vector3d(46, 145, 26);
  EXPECT_FALSE(IsTPose(bent));
  // Both arms stretched horizontally to the front.
  JointPositions forward = t;
  forward.col(kRElbow) = Eigen::Vector3d(-18, 145, 28);
  forward.col(kRWrist) = Eigen::Vector3d(-18, 145, 54);
  forward.col(kLElbow) = Eigen::Vector3d(18, 145, 28);
  forward.col(kLWrist) = Eigen::Vector3d(18, 145, 54);
  EXPECT_FALSE(IsTPose(forward));
}

TEST(BvhTPose, DazFrameZeroIsDropped) {
  const std::string path = kDataDir + "/cmu_02_01_head.bvh";
  const MotionClip autoc = LoadMotionClip(path);
  EXPECT_EQ(autoc.rig, "daz");
  EXPECT_EQ(autoc.path, path);
  EXPECT_DOUBLE_EQ(autoc.frame_time, 0.00833333);
  EXPECT_TRUE(autoc.dropped_tpose);
  ASSERT_EQ(autoc.joints_in_world.size(), 40u);

  const MotionClip keep = LoadMotionClip(path, TPosePolicy::kKeep);
  EXPECT_FALSE(keep.dropped_tpose);
  ASSERT_EQ(keep.joints_in_world.size(), 41u);
  EXPECT_TRUE(IsTPose(keep.joints_in_world[0]));
  EXPECT_FALSE(IsTPose(keep.joints_in_world[1]));
  EXPECT_EQ(keep.joints_in_world[1], autoc.joints_in_world[0]);

  const MotionClip drop = LoadMotionClip(path, TPosePolicy::kDrop);
  EXPECT_TRUE(drop.dropped_tpose);
  ASSERT_EQ(drop.joints_in_world.size(), 40u);
  EXPECT_EQ(drop.joints_in_world[0], autoc.joints_in_world[0]);
}

TEST(BvhTPose, AsfFrameZeroIsKept) {
  const std::string path = kDataDir + "/cmu_16_01_head.bvh";
  const MotionClip autoc = LoadMotionClip(path);
  EXPECT_EQ(autoc.rig, "cmu-asf");
  EXPECT_FALSE(autoc.dropped_tpose);
  ASSERT_EQ(autoc.joints_in_world.size(), 40u);
  EXPECT_FALSE(IsTPose(autoc.joints_in_world[0]));

  const MotionClip keep = LoadMotionClip(path, TPosePolicy::kKeep);
  EXPECT_FALSE(keep.dropped_tpose);
  EXPECT_EQ(keep.joints_in_world.size(), 40u);

  // kDrop drops frame 0 even when it is not a T-pose.
  const MotionClip drop = LoadMotionClip(path, TPosePolicy::kDrop);
  EXPECT_TRUE(drop.dropped_tpose);
  ASSERT_EQ(drop.joints_in_world.size(), 39u);
  EXPECT_EQ(drop.joints_in_world[0], autoc.joints_in_world[1]);
}

// ---------------------------------------------------------------------------
// The shared data (skipped when ../shared is absent).

TEST(BvhShared, AllCmuFilesStartWithATPose) {
  const std::string dir = test::SharedPath("data/cmu-bvh/bvh");
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "shared data not found: " << dir;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".bvh") continue;
    SCOPED_TRACE(entry.path().string());
    const BvhMotion m = ReadBvh(entry.path().string());
    EXPECT_EQ(DetectRig(m).name, "daz");
    const MotionClip clip = ExtractJoints(m, DetectRig(m), TPosePolicy::kKeep);
    ASSERT_GE(clip.joints_in_world.size(), 2u);
    EXPECT_TRUE(IsTPose(clip.joints_in_world[0]));
    // Frame 1 can be a T-pose too (03_02 and 09_10 start in one), so check
    // that the detector is not always true on the motion itself.
    EXPECT_FALSE(IsTPose(clip.joints_in_world[clip.joints_in_world.size() / 2]));
    ++files;
  }
  EXPECT_EQ(files, 57);
}

TEST(BvhShared, OriginalSkeletonWholeFile) {
  const std::string path = test::SharedPath("data/cmu-bvh-original-skeleton/16_01.bvh");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not found: " << path;
  const MotionClip clip = LoadMotionClip(path);
  EXPECT_EQ(clip.rig, "cmu-asf");
  EXPECT_FALSE(clip.dropped_tpose);
  EXPECT_EQ(clip.joints_in_world.size(), 322u);
}

TEST(BvhShared, LargeFileParsesCompletely) {
  const std::string path = test::SharedPath("data/cmu-bvh/bvh/01_01.bvh");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not found: " << path;
  const BvhMotion m = ReadBvh(path);
  EXPECT_EQ(m.frames.size(), 2752u);  // manifest: 2751 frames + the T-pose
  EXPECT_EQ(m.num_channels, 132);
}

}  // namespace
}  // namespace plcr
