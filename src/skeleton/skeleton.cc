#include "skeleton/skeleton.h"

#include "util/error.h"

#include <Eigen/Geometry>

#include <cmath>

namespace plcr {
namespace {

constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "waist",      "spine",   "chest",   "neck",  "head",   "head_top", "r_shoulder", "r_elbow", "r_wrist",
    "l_shoulder", "l_elbow", "l_wrist", "r_hip", "r_knee", "r_ankle",  "l_hip",      "l_knee",  "l_ankle"};

constexpr std::array<int, kNumJoints> kParents = {-1, 0, 1, 2, 3, 4, 2, 6, 7, 2, 9, 10, 0, 12, 13, 0, 15, 16};

Eigen::Vector3d SafeUnit(const Eigen::Vector3d& v, const Eigen::Vector3d& fallback) {
  const double n = v.norm();
  return n > 1e-12 ? Eigen::Vector3d(v / n) : fallback;
}

}  // namespace

PoseVector ToPoseVector(const JointPositions& joints) { return Eigen::Map<const PoseVector>(joints.data()); }

JointPositions ToJointPositions(const PoseVector& pose) { return Eigen::Map<const JointPositions>(pose.data()); }

std::string_view JointName(int joint) {
  PLCR_CHECK(joint >= 0 && joint < kNumJoints);
  return kJointNames[joint];
}

std::optional<int> JointFromName(std::string_view name) {
  for (int j = 0; j < kNumJoints; ++j)
    if (kJointNames[j] == name) return j;
  return std::nullopt;
}

int JointParent(int joint) {
  PLCR_CHECK(joint >= 0 && joint < kNumJoints);
  return kParents[joint];
}

const std::array<int, kNumJoints>& JointsRootFirst() {
  // Parents have smaller indices than their children in our ordering.
  static const std::array<int, kNumJoints> order = [] {
    std::array<int, kNumJoints> o{};
    for (int j = 0; j < kNumJoints; ++j) o[j] = j;
    return o;
  }();
  return order;
}

const std::array<Bone, kNumBones>& Bones() {
  static const std::array<Bone, kNumBones> bones = [] {
    std::array<Bone, kNumBones> b{};
    for (int c = 1; c < kNumJoints; ++c) b[c - 1] = Bone{kParents[c], c};
    return b;
  }();
  return bones;
}

bool IsLeftJoint(int joint) { return JointName(joint).substr(0, 2) == "l_"; }
bool IsRightJoint(int joint) { return JointName(joint).substr(0, 2) == "r_"; }

JointPositions ToCanonicalFrame(const JointPositions& joints_in_world, Eigen::Matrix3d* canonical_from_world) {
  JointPositions centred = joints_in_world.colwise() - joints_in_world.col(kWaist);
  const Eigen::Vector3d across = joints_in_world.col(kLHip) - joints_in_world.col(kRHip);
  // Heading: angle of the hip line in the ground (x, z) plane; rotate it onto +x.
  const double angle = std::atan2(across.z(), across.x());
  // Rotation about +y by +angle maps (cos a, ., sin a) to (1, ., 0):
  // R_y(a) * (cos a, 0, sin a) = (cos^2 + sin^2, 0, -sin cos + cos sin) = (1, 0, 0).
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
  if (canonical_from_world) *canonical_from_world = rotation;
  return rotation * centred;
}

double ChestWaistDistance(const JointPositions& joints) { return (joints.col(kChest) - joints.col(kWaist)).norm(); }

bool SkeletonNormalizer::IsRigidBone(int child_joint) {
  return child_joint == kRHip || child_joint == kLHip || child_joint == kRShoulder || child_joint == kLShoulder ||
         child_joint == kNeck;
}

Eigen::Matrix3d RigidGroupFrame(const JointPositions& joints, int rigid_child_joint) {
  const bool pelvis = rigid_child_joint == kRHip || rigid_child_joint == kLHip;
  // The segment the group hangs on, pointing up the spine.
  const Eigen::Vector3d along = pelvis ? Eigen::Vector3d(joints.col(kSpine) - joints.col(kWaist))
                                       : Eigen::Vector3d(joints.col(kChest) - joints.col(kSpine));
  const Eigen::Vector3d across = pelvis ? Eigen::Vector3d(joints.col(kLHip) - joints.col(kRHip))
                                        : Eigen::Vector3d(joints.col(kLShoulder) - joints.col(kRShoulder));
  const Eigen::Vector3d y = SafeUnit(along, Eigen::Vector3d::UnitY());
  Eigen::Vector3d x = across - across.dot(y) * y;
  x = SafeUnit(x, SafeUnit(y.unitOrthogonal(), Eigen::Vector3d::UnitX()));
  Eigen::Matrix3d frame;
  frame.col(0) = x;
  frame.col(1) = y;
  frame.col(2) = x.cross(y);
  return frame;
}

SkeletonNormalizer::SkeletonNormalizer(const std::array<double, kNumBones>& mean_bone_length,
                                       const std::array<Eigen::Vector3d, kNumBones>& rigid_direction_in_parent)
    : mean_bone_length_(mean_bone_length), rigid_direction_in_parent_(rigid_direction_in_parent) {}

SkeletonNormalizer SkeletonNormalizer::Fit(const std::vector<JointPositions>& poses) {
  PLCR_CHECK(!poses.empty());
  SkeletonNormalizer result;
  std::array<double, kNumBones> length_sum{};
  std::array<Eigen::Vector3d, kNumBones> direction_sum;
  for (auto& d : direction_sum) d.setZero();
  for (const JointPositions& joints : poses) {
    for (const Bone& bone : Bones()) {
      const Eigen::Vector3d v = joints.col(bone.child) - joints.col(bone.parent);
      length_sum[bone.child - 1] += v.norm();
      if (IsRigidBone(bone.child)) {
        const Eigen::Matrix3d frame = RigidGroupFrame(joints, bone.child);
        direction_sum[bone.child - 1] += frame.transpose() * SafeUnit(v, Eigen::Vector3d::UnitY());
      }
    }
  }
  for (int b = 0; b < kNumBones; ++b) {
    result.mean_bone_length_[b] = length_sum[b] / static_cast<double>(poses.size());
    result.rigid_direction_in_parent_[b] =
        IsRigidBone(b + 1) ? SafeUnit(direction_sum[b], Eigen::Vector3d::UnitY()) : Eigen::Vector3d::Zero();
  }
  return result;
}

JointPositions SkeletonNormalizer::Normalize(const JointPositions& joints) const {
  JointPositions out;
  out.col(kWaist) = joints.col(kWaist);
  // Frames of the rigid groups come from the input pose (they carry its twist).
  const Eigen::Matrix3d pelvis_frame = RigidGroupFrame(joints, kRHip);
  const Eigen::Matrix3d torso_frame = RigidGroupFrame(joints, kRShoulder);
  for (int child : JointsRootFirst()) {
    if (child == kWaist) continue;
    const int parent = kParents[child];
    const int b = child - 1;
    Eigen::Vector3d direction;
    if (IsRigidBone(child)) {
      const Eigen::Matrix3d& frame = (child == kRHip || child == kLHip) ? pelvis_frame : torso_frame;
      direction = frame * rigid_direction_in_parent_[b];
    } else {
      direction = SafeUnit(joints.col(child) - joints.col(parent), Eigen::Vector3d::UnitY());
    }
    out.col(child) = out.col(parent) + mean_bone_length_[b] * direction;
  }
  return out;
}

double SkeletonNormalizer::SumSquaredBoneLength() const {
  double sum = 0.0;
  for (double l : mean_bone_length_) sum += l * l;
  return sum;
}

JointPositions ScaleBones(const JointPositions& joints, const std::array<double, kNumBones>& scale) {
  JointPositions out;
  out.col(kWaist) = joints.col(kWaist);
  for (int child : JointsRootFirst()) {
    if (child == kWaist) continue;
    const int parent = JointParent(child);
    out.col(child) = out.col(parent) + scale[child - 1] * (joints.col(child) - joints.col(parent));
  }
  return out;
}

int BodyGroupOfBone(int bone) {
  switch (bone + 1) {  // the bone's child joint
    case kSpine: return 0;
    case kChest: return 1;
    case kNeck: return 2;
    case kHead: return 3;
    case kHeadTop: return 4;
    case kRShoulder:
    case kLShoulder: return 5;
    case kRElbow:
    case kLElbow: return 6;
    case kRWrist:
    case kLWrist: return 7;
    case kRHip:
    case kLHip: return 8;
    case kRKnee:
    case kLKnee: return 9;
    default: return 10;  // ankles: the shins
  }
}

}  // namespace plcr
