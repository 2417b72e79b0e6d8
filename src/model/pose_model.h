// The trained PLCR model: skeleton statistics, global mean pose, the
// hierarchical pose tree and one PCA block per node (paper Sec. 3.2-3.3).
// Pure data plus queries; Eigen only. Training is in model/train.h, the file
// format in io/model_file.h.
#pragma once

#include "skeleton/skeleton.h"

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace plcr {

// Why a node is a leaf: kNone for inner nodes. In the order of their names,
// so a map keyed by it lists them as a map keyed by the name would.
enum class LeafReason { kNone, kMaxDepth, kMinChildSize, kMinNodeSize, kSubspaceCount };

// The name the model file stores and plcr model info / train print: "" (kNone),
// "max_depth", "min_child_size", "min_node_size", "subspace_count".
std::string_view Name(LeafReason reason);
// Name's inverse; nullopt for a name it does not give.
std::optional<LeafReason> LeafReasonFromName(std::string_view name);

struct PoseTreeNode {
  int parent = -1;                             // -1 for the root (node 0)
  std::vector<int> children;                   // empty for a leaf
  int depth = 0;                               // root = 0
  int num_poses = 0;                           // training poses in this node's cluster
  LeafReason leaf_reason = LeafReason::kNone;  // why the node is a leaf (kNone for inner nodes)
  // LRR's estimate of the number of subspaces in the node (-1 when not computed).
  double estimated_subspaces = -1.0;
};

// The bases of one node, in the model frame (54-vectors, unit norm columns).
struct NodeBlock {
  // Column 0 is the node mean minus the global mean when has_mean_column,
  // then the node's principal components by decreasing variance.
  Eigen::MatrixXd bases;  // 54 x D_i
  // Variance of the training poses' coefficient along each column (for the
  // mean column, |node_mean - global_mean|^2): the scale of a Gaussian prior.
  Eigen::VectorXd variances;
  bool has_mean_column = false;
  PoseVector node_mean = PoseVector::Zero();
  // Share of the node's variance explained by its principal components.
  double explained_variance = 0.0;
};

// PCA block of one action class (walking, ...): the dictionary of the
// Ramakrishna et al. 2012 baseline is these blocks concatenated.
struct CategoryBlock {
  std::string category;
  int num_poses = 0;
  NodeBlock block;
};

// Where the training data came from.
struct TrainingDataSummary {
  int num_trials = 0;
  int num_poses = 0;
  int stride = 1;  // every stride-th frame of every file; 0 = each file at the pose rate (training_options)
  std::map<std::string, int> poses_per_category;
  std::vector<std::string> trials;  // trial ids used, in order
};

class PoseModel {
 public:
  SkeletonNormalizer skeleton;
  PoseVector global_mean = PoseVector::Zero();
  std::vector<PoseTreeNode> nodes;             // node 0 is the root; parents before children
  std::vector<NodeBlock> blocks;               // one per node
  std::vector<CategoryBlock> category_blocks;  // sorted by category name
  // Training options as "name" -> value text (what `plcr train` was given).
  std::map<std::string, std::string> training_options;
  TrainingDataSummary data;
  // What a user must know of the model: "license" (the terms its training data
  // puts on it), "sources" (the datasets), "name". Format version 2 and later.
  std::map<std::string, std::string> metadata;

  int NumNodes() const { return static_cast<int>(nodes.size()); }
  int NumLeaves() const;
  int Depth() const;  // max node depth
  int NumBases() const;
  // Shortest-path length (edges) between two nodes of the tree.
  int NodeDistance(int a, int b) const;
  // Nodes from the root down to `node` (inclusive).
  std::vector<int> PathFromRoot(int node) const;
  // Structural invariants (tree shape, block sizes); "" when fine.
  std::string Validate() const;
};

}  // namespace plcr
