#include "internal/rig.h"

#include "io/bvh_writer.h"

#include "util/error.h"

#include <Eigen/Geometry>

namespace plcr {
namespace {

// End Site offset, as a fraction of the leaf bone's length.
constexpr double kEndSiteFraction = 0.1;
// Bones shorter than this (cm) have no direction: the joint keeps its parent's rotation.
constexpr double kMinBoneLength = 1e-9;

std::vector<int> ChildrenOf(int joint) {
  std::vector<int> children;
  for (int j = 0; j < kNumJoints; ++j)
    if (JointParent(j) == joint) children.push_back(j);
  return children;
}

void AddJoint(int joint, int parent_node, int depth, const std::array<double, kNumBones>& bone_lengths,
              std::vector<RigNode>* nodes) {
  const std::vector<int> children = ChildrenOf(joint);
  RigNode node;
  node.name = std::string(JointName(joint));
  node.parent = parent_node;
  node.depth = depth;
  node.joint = joint;
  if (joint != kWaist) node.offset = BvhRestDirection(joint) * bone_lengths[joint - 1];
  if (children.empty()) {
    node.leaf = true;
    node.end_site = BvhRestDirection(joint) * (kEndSiteFraction * bone_lengths[joint - 1]);
  } else {
    node.aim_from = joint;
    node.aim_to = children[0];
  }
  const int index = static_cast<int>(nodes->size());
  nodes->push_back(node);
  if (children.empty()) return;
  AddJoint(children[0], index, depth + 1, bone_lengths, nodes);
  for (size_t i = 1; i < children.size(); ++i) {
    RigNode link;
    link.name = node.name + "_to_" + std::string(JointName(children[i]));
    link.parent = index;
    link.depth = depth + 1;
    link.joint = joint;
    link.aim_from = joint;
    link.aim_to = children[i];
    const int link_index = static_cast<int>(nodes->size());
    nodes->push_back(link);
    AddJoint(children[i], link_index, depth + 2, bone_lengths, nodes);
  }
}

}  // namespace

std::vector<RigNode> BuildRig(const std::array<double, kNumBones>& bone_lengths) {
  std::vector<RigNode> nodes;
  AddJoint(kWaist, -1, 0, bone_lengths, &nodes);
  for (const RigNode& n : nodes)
    if (n.parent >= 0) ++nodes[n.parent].num_children;
  return nodes;
}

void RigLocalRotations(const std::vector<RigNode>& nodes, const JointPositions& joints,
                       std::vector<Eigen::Matrix3d>* local) {
  local->resize(nodes.size());
  std::vector<Eigen::Matrix3d> global(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    const RigNode& n = nodes[i];
    const Eigen::Matrix3d parent = n.parent < 0 ? Eigen::Matrix3d::Identity() : global[n.parent];
    Eigen::Matrix3d& r = (*local)[i];
    r = Eigen::Matrix3d::Identity();
    if (n.aim_to >= 0) {
      const Eigen::Vector3d bone = joints.col(n.aim_to) - joints.col(n.aim_from);
      if (bone.norm() > kMinBoneLength) {
        // The bone in the parent's frame; the least rotation from the rest direction onto it.
        const Eigen::Vector3d target = (parent.transpose() * bone).normalized();
        r = Eigen::Quaterniond::FromTwoVectors(BvhRestDirection(n.aim_to), target).toRotationMatrix();
      }
    }
    global[i] = parent * r;
  }
}

}  // namespace plcr
