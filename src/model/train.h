// Training (paper Sec. 3.2-3.3): poses in, a pose tree with a PCA block per
// node out. `plcr train` is a thin wrapper around LoadDatasets (io/dataset.h) + TrainModel.
#pragma once

#include "model/lrr.h"
#include "model/pose_model.h"
#include "model/spectral.h"

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace plcr {

struct TrainOptions {
  // Tree shape (paper: K = 2; the rest as plcr-spec.md).
  int branch_factor = 2;    // K, children per inner node
  int max_depth = 7;        // the root has depth 0
  int min_node_size = 40;   // nodes with fewer poses are not split
  int min_child_size = 10;  // a split making a smaller child is refused
  // Stop when LRR's subspace estimate is < K. Off by default: on the CMU main set the
  // estimate is ~1 at every node (docs/method.md "Training: clustering, stopping, blocks"), so the rule would keep only
  // the root.
  bool use_subspace_count = false;
  double subspace_tau = 0.1;  // tau of that estimate
  // Subspace clustering.
  LrrOptions lrr;
  int affinity_rank = 16;  // leading singular directions of Z used in the affinity
  int kmeans_restarts = 8;
  // Blocks.
  double explained_variance = 0.9;  // PCs per node: enough to explain this share...
  int max_bases_per_node = 10;      // ...but at most this many
  bool node_mean_column = true;     // first column: node mean minus global mean
  // Per-action-class blocks (the Ramakrishna baseline's dictionary).
  double category_explained_variance = 0.95;
  int max_bases_per_category = 15;
  // Body proportions. Every pose is normalized to the training mean skeleton;
  // with proportion_jitter > 0 each pose then gets a body of its own: every
  // body group's bones (BodyGroupOfBone) scaled by exp(N(0, jitter^2)), seeded
  // by the pose's index, so the blocks span people's proportions.
  double proportion_jitter = 0.0;
  // Callers with data of several rigs (plcr train, plcr eval) normalize each
  // rig's poses to its own mean skeleton (TrainModel's body_groups).
  bool skeleton_per_rig = false;
  // With skeleton_per_rig and several rigs: the root's children are the rigs
  // (one per body group, largest first), each clustered in its own subtree,
  // so one set's poses never share a node below the root with another's.
  bool subtree_per_rig = false;
  // Misc.
  uint64_t seed = 1;
  int threads = 0;  // 0 = all hardware threads

  bool Check(std::string* error) const;
  // name -> value text, stored in the model.
  std::map<std::string, std::string> ToMap() const;
};

struct TrainSummary {
  int num_poses = 0;
  int num_nodes = 0;
  int num_leaves = 0;
  int depth = 0;
  int num_bases = 0;
  std::vector<int> nodes_per_depth;
  std::vector<int> leaves_per_depth;
  std::map<LeafReason, int> leaf_reasons;  // in the order of their names
  double load_seconds = 0.0;
  double cluster_seconds = 0.0;
  double blocks_seconds = 0.0;
  double total_seconds = 0.0;
  int lrr_iterations_max = 0;
  int lrr_not_converged = 0;
  std::vector<int> leaf_of_pose;  // the leaf node each training pose ends in
};

using ProgressFn = std::function<void(const std::string&)>;

// Poses are joints in the world frame of their mocap file (y up); they are
// canonicalized, normalized (statistics learned from them) and clustered.
// categories (optional, one per pose) give the per-class blocks. body_groups
// (optional, one per pose, e.g. the rig of its file) normalize each group to
// its own mean skeleton instead of all to one, so the blocks keep the bodies'
// proportions; the model's skeleton is still the mean of all poses.
PoseModel TrainModel(const std::vector<JointPositions>& joints_in_world, const TrainOptions& options,
                     TrainSummary* summary = nullptr, const ProgressFn& progress = nullptr,
                     const std::vector<std::string>& categories = {}, const std::vector<int>& body_groups = {});

// Canonical frame + normalization + canonical frame again (the hips move a
// little when the rigid parts get their mean shape).
PoseVector PrepareTrainingPose(const SkeletonNormalizer& skeleton, const JointPositions& joints_in_world);

// The PCA block of a set of model-frame poses (columns), as TrainModel makes it.
NodeBlock MakeBlock(const Eigen::MatrixXd& poses, const PoseVector& global_mean, bool mean_column,
                    double explained_variance, int max_bases);

}  // namespace plcr
