// The 18-joint skeleton of plcr (README "Skeleton, frames and units"), poses as 54-vectors,
// the canonical frame and the bone-length normalization of the paper (Sec. 3.2).
// Eigen only.
#pragma once

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace plcr {

inline constexpr int kNumJoints = 18;
inline constexpr int kPoseDim = 3 * kNumJoints;  // 54

enum Joint : int {
  kWaist = 0,
  kSpine,
  kChest,
  kNeck,
  kHead,
  kHeadTop,
  kRShoulder,
  kRElbow,
  kRWrist,
  kLShoulder,
  kLElbow,
  kLWrist,
  kRHip,
  kRKnee,
  kRAnkle,
  kLHip,
  kLKnee,
  kLAnkle,
};

// Joint positions, one column per joint (x, y, z), in the frame the name of
// the variable says (e.g. joints_in_model).
using JointPositions = Eigen::Matrix<double, 3, kNumJoints>;
// The same numbers as one column: joint l at rows 3l..3l+2.
using PoseVector = Eigen::Matrix<double, kPoseDim, 1>;

PoseVector ToPoseVector(const JointPositions& joints);
JointPositions ToJointPositions(const PoseVector& pose);

// Name of a joint ("waist", "r_shoulder", ...), and the reverse lookup.
std::string_view JointName(int joint);
std::optional<int> JointFromName(std::string_view name);

// Parent of each joint in the kinematic tree (-1 for the waist, the root).
int JointParent(int joint);
// Joints in an order where every parent comes before its children.
const std::array<int, kNumJoints>& JointsRootFirst();

// A bone joins a parent joint to a child joint; there is one per non-root
// joint, indexed by the child: bone b = (JointParent(b), b) for b = 1..17.
inline constexpr int kNumBones = kNumJoints - 1;
struct Bone {
  int parent;
  int child;
};
const std::array<Bone, kNumBones>& Bones();

// True for the left side of the body (l_*), used for drawing and mirroring.
bool IsLeftJoint(int joint);
bool IsRightJoint(int joint);

// Canonical frame of the spec: waist at the origin, +y up, and a rotation
// about +y that puts (l_hip - r_hip), projected on the ground plane, along +x.
// The subject then faces +z. Input must already be y-up.
// Returns the rotation (about y) applied after removing the waist translation.
JointPositions ToCanonicalFrame(const JointPositions& joints_in_world, Eigen::Matrix3d* canonical_from_world = nullptr);

// Distance between chest and waist, the unit of the paper's errors.
double ChestWaistDistance(const JointPositions& joints);

// The joints relative to the waist (the waist at the origin), in the same frame and units.
inline JointPositions RootRelative(const JointPositions& joints) { return joints.colwise() - joints.col(kWaist); }

// Normalization of the paper (Sec. 3.2), as the spec reads it: every bone gets
// the training mean length; the rigid parts (waist->hips, chest->shoulders,
// chest->neck) also get the training mean direction, expressed in the frame of
// their parent segment (so torso twist is kept); then the pose is reassembled
// from the root.
class SkeletonNormalizer {
 public:
  // Rigid bones: their direction is fixed in the parent segment's frame.
  static bool IsRigidBone(int child_joint);

  SkeletonNormalizer() = default;
  // Learns mean bone lengths and the rigid parts' mean local directions from
  // poses (any frame; the statistics are rotation invariant).
  static SkeletonNormalizer Fit(const std::vector<JointPositions>& poses);
  // Builds from stored statistics (model file).
  SkeletonNormalizer(const std::array<double, kNumBones>& mean_bone_length,
                     const std::array<Eigen::Vector3d, kNumBones>& rigid_direction_in_parent);

  JointPositions Normalize(const JointPositions& joints) const;

  // Bone b is indexed by its child joint minus one.
  const std::array<double, kNumBones>& mean_bone_length() const { return mean_bone_length_; }
  const std::array<Eigen::Vector3d, kNumBones>& rigid_direction_in_parent() const { return rigid_direction_in_parent_; }
  // Sum over bones of the squared mean length (Ramakrishna's alpha^2).
  double SumSquaredBoneLength() const;

 private:
  std::array<double, kNumBones> mean_bone_length_{};
  // For rigid bones only: unit direction in the parent segment's frame.
  std::array<Eigen::Vector3d, kNumBones> rigid_direction_in_parent_{};
};

// The pose reassembled from the root with bone b (child joint b + 1) scaled by
// scale[b]: every joint keeps the directions of its bones.
JointPositions ScaleBones(const JointPositions& joints, const std::array<double, kNumBones>& scale);

// Body proportions as groups of bones, left and right together: the lower,
// middle and upper torso, neck, head, shoulder width, upper arm, forearm, hip
// width, thigh, shin. BodyGroupOfBone(b) is the group of bone b.
inline constexpr int kNumBodyGroups = 11;
int BodyGroupOfBone(int bone);

// Frame of the segment a rigid group hangs on: the pelvis (for the hips) or
// the upper torso (for shoulders and neck). Columns: x (subject's left, made
// orthogonal to y), y (along the segment, up the spine), z = x cross y.
Eigen::Matrix3d RigidGroupFrame(const JointPositions& joints, int rigid_child_joint);

}  // namespace plcr
