#include "model/pose_model.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace plcr {

std::string_view Name(LeafReason reason) {
  switch (reason) {
    case LeafReason::kNone: return "";
    case LeafReason::kMaxDepth: return "max_depth";
    case LeafReason::kMinChildSize: return "min_child_size";
    case LeafReason::kMinNodeSize: return "min_node_size";
    case LeafReason::kSubspaceCount: return "subspace_count";
  }
  return "";
}

std::optional<LeafReason> LeafReasonFromName(std::string_view name) {
  for (LeafReason r : {LeafReason::kNone, LeafReason::kMaxDepth, LeafReason::kMinChildSize, LeafReason::kMinNodeSize,
                       LeafReason::kSubspaceCount})
    if (Name(r) == name) return r;
  return std::nullopt;
}

int PoseModel::NumLeaves() const {
  return static_cast<int>(
      std::count_if(nodes.begin(), nodes.end(), [](const PoseTreeNode& n) { return n.children.empty(); }));
}

int PoseModel::Depth() const {
  int depth = 0;
  for (const PoseTreeNode& n : nodes) depth = std::max(depth, n.depth);
  return depth;
}

int PoseModel::NumBases() const {
  int total = 0;
  for (const NodeBlock& b : blocks) total += static_cast<int>(b.bases.cols());
  return total;
}

int PoseModel::NodeDistance(int a, int b) const {
  int distance = 0;
  while (a != b) {
    if (nodes[a].depth >= nodes[b].depth)
      a = nodes[a].parent;
    else
      b = nodes[b].parent;
    ++distance;
  }
  return distance;
}

std::vector<int> PoseModel::PathFromRoot(int node) const {
  std::vector<int> path;
  for (int n = node; n >= 0; n = nodes[n].parent) path.push_back(n);
  std::reverse(path.begin(), path.end());
  return path;
}

std::string PoseModel::Validate() const {
  const int m = NumNodes();
  if (m == 0) return "the tree has no nodes";
  if (static_cast<int>(blocks.size()) != m)
    return "the tree has " + std::to_string(m) + " nodes but " + std::to_string(blocks.size()) + " blocks";
  if (nodes[0].parent != -1 || nodes[0].depth != 0) return "node 0 is not a root at depth 0";
  for (int i = 0; i < m; ++i) {
    const PoseTreeNode& n = nodes[i];
    const std::string where = "node " + std::to_string(i) + ": ";
    if (i > 0) {
      if (n.parent < 0 || n.parent >= i)
        return where + "parent " + std::to_string(n.parent) + " is not an earlier node";
      if (n.depth != nodes[n.parent].depth + 1) return where + "depth is not its parent's + 1";
      const auto& siblings = nodes[n.parent].children;
      if (std::find(siblings.begin(), siblings.end(), i) == siblings.end())
        return where + "its parent does not list it as a child";
    }
    int64_t child_poses = 0;  // a file's pose counts can be anything up to INT_MAX: no overflow
    for (int c : n.children) {
      if (c <= i || c >= m) return where + "child " + std::to_string(c) + " out of range";
      if (nodes[c].parent != i) return where + "child " + std::to_string(c) + " names another parent";
      child_poses += nodes[c].num_poses;
    }
    if (!n.children.empty() && child_poses != n.num_poses)
      return where + "children hold " + std::to_string(child_poses) + " poses, the node " + std::to_string(n.num_poses);
    if (n.num_poses <= 0) return where + "has no poses";
    const NodeBlock& b = blocks[i];
    if (b.bases.rows() != kPoseDim) return where + "block has " + std::to_string(b.bases.rows()) + " rows, expected 54";
    if (b.bases.cols() < 1) return where + "block has no bases";
    if (b.variances.size() != b.bases.cols()) return where + "block variances do not match its bases";
    for (Eigen::Index c = 0; c < b.bases.cols(); ++c)
      if (std::abs(b.bases.col(c).norm() - 1.0) > 1e-6)
        return where + "basis " + std::to_string(c) + " is not unit norm";
    if (!b.bases.allFinite() || !b.variances.allFinite() || !b.node_mean.allFinite())
      return where + "block has non-finite numbers";
  }
  for (const CategoryBlock& c : category_blocks)
    if (c.block.bases.rows() != kPoseDim || c.block.bases.cols() < 1 ||
        c.block.variances.size() != c.block.bases.cols() || !c.block.bases.allFinite())
      return "category block '" + c.category + "' has a wrong shape or non-finite numbers";
  if (!global_mean.allFinite()) return "global mean has non-finite numbers";
  return "";
}

}  // namespace plcr
