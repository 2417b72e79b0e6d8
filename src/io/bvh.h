// BVH motion files: reader, forward kinematics, rig tables that map a rig's
// joints to the 18 plcr joints, and the leading T-pose detection.
#pragma once

#include "skeleton/skeleton.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace plcr {

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhJoint {
  std::string name;  // "End Site" joints get "<parent name>/End Site"
  int parent = -1;   // index into BvhMotion::joints, -1 for a root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<BvhChannel> channels;  // in file order
  int first_channel = 0;             // index of its first value in a frame row
  bool is_end_site = false;
};

struct BvhMotion {
  std::string path;              // file it was read from (for messages)
  std::vector<BvhJoint> joints;  // parents before children, file order
  int num_channels = 0;
  double frame_time = 0.0;  // seconds, as the header says
  // frames[f] has num_channels values; rotations in degrees.
  std::vector<std::vector<double>> frames;

  // Index of the joint with this exact name, or -1.
  int FindJoint(const std::string& name) const;
  // World positions of every joint (and end site) at frame f, in file units:
  // global = parent_global * T(offset + position channels) * R(channels in order).
  std::vector<Eigen::Vector3d> ForwardKinematics(int frame) const;
};

// Reads a BVH file. Handles LF and CRLF, any channel order, any whitespace.
// Throws InputError naming the file, line and what was expected.
BvhMotion ReadBvh(const std::string& path);
// Same, from text already in memory (path is used in messages only).
BvhMotion ParseBvh(const std::string& text, const std::string& path);

// How a rig's joints give the 18 plcr joints. A source is one BVH joint name,
// the midpoint of two or more ("a+b"), a weighted sum ("a*0.7+b*0.3", the
// weights summing to 1: a point on the segment a-b), or the end site of a
// joint ("a/End Site").
struct RigTable {
  std::string name;                            // "daz", "cmu-asf", ...
  std::array<std::string, kNumJoints> source;  // per plcr joint, see above
  double centimetres_per_unit = 1.0;           // scale to centimetres
  // The rig's files may start with an added T-pose frame (TPosePolicy::kAuto
  // drops frame 0 only when this is true and the frame looks like one).
  bool leading_tpose = true;
};

// The built-in tables (docs/method.md "Rigs").
const std::vector<RigTable>& BuiltinRigs();
// The first built-in rig whose every source exists in the motion; throws
// InputError listing the missing joints of the closest rig otherwise.
const RigTable& DetectRig(const BvhMotion& motion);

enum class TPosePolicy { kAuto, kDrop, kKeep };

struct MotionClip {
  std::string path;
  std::string rig;
  double frame_time = 0.0;
  bool dropped_tpose = false;
  // Per kept frame, the 18 joints in centimetres, y up, world frame of the file.
  std::vector<JointPositions> joints_in_world;
};

// True when the pose looks like a T-pose: both upper arms and forearms within
// 20 degrees of horizontal, both elbows nearly straight (within 25 degrees),
// and each upper arm pointing outwards (within 45 degrees of the shoulder line
// seen from above).
bool IsTPose(const JointPositions& joints);

// Maps every frame through the rig; kAuto drops frame 0 when IsTPose says so.
MotionClip ExtractJoints(const BvhMotion& motion, const RigTable& rig, TPosePolicy tpose = TPosePolicy::kAuto);

// ReadBvh + DetectRig + ExtractJoints.
MotionClip LoadMotionClip(const std::string& path, TPosePolicy tpose = TPosePolicy::kAuto);

}  // namespace plcr
