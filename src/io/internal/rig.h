// The skeleton of io's animation writers (the BVH, the glTF binary): the
// joints' hierarchy with the link joints, the rest offsets, and each joint's
// local rotation for a pose. bvh_writer.h says what the rest pose and the
// rotations are; BvhStreamWriter and GltfStreamWriter both use these, so the
// two files carry the same rig and the same rotations.
#pragma once

#include "skeleton/skeleton.h"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace plcr {

// One joint of the rig: a plcr joint, or a link joint (zero offset) that aims
// one extra child of a joint with several children. The nodes come parent
// first (depth-first, the BVH's order).
struct RigNode {
  std::string name;
  int parent = -1;  // node index
  int depth = 0;
  int joint = -1;                                    // the plcr joint at this node's origin
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // from the parent node, rest pose, cm
  int aim_from = -1, aim_to = -1;                    // plcr joints of the bone its rotation aims (-1: leaf)
  bool leaf = false;                                 // gets an End Site
  Eigen::Vector3d end_site = Eigen::Vector3d::Zero();
  int num_children = 0;  // child nodes
};

// The rig of these bone lengths (cm; index child - 1), which are checked by
// the caller (finite, > 0).
std::vector<RigNode> BuildRig(const std::array<double, kNumBones>& bone_lengths);

// The local rotation (parent node frame) of every node for joints (finite):
// the least rotation from the rest direction of its aimed bone onto the
// bone's direction in the parent's global frame; identity for a leaf or a
// bone shorter than 1e-9 cm. *local is resized to the nodes.
void RigLocalRotations(const std::vector<RigNode>& nodes, const JointPositions& joints,
                       std::vector<Eigen::Matrix3d>* local);

}  // namespace plcr
