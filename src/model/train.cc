#include "model/train.h"

#include "util/error.h"
#include "util/parallel.h"
#include "util/timer.h"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace plcr {

bool TrainOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (branch_factor < 2) return fail("branch factor K must be >= 2, got " + std::to_string(branch_factor));
  if (max_depth < 0 || max_depth > 30) return fail("max_depth must be in [0, 30], got " + std::to_string(max_depth));
  if (min_child_size < 1) return fail("min_child_size must be >= 1, got " + std::to_string(min_child_size));
  if (min_node_size < branch_factor * min_child_size)
    return fail(fmt::format("min_node_size ({}) must be >= K * min_child_size ({})", min_node_size,
                            branch_factor * min_child_size));
  if (!(subspace_tau > 0 && subspace_tau <= 1))
    return fail(fmt::format("subspace_tau must be in (0, 1], got {}", subspace_tau));
  if (!lrr.Check(error)) return false;
  if (affinity_rank < 1 || affinity_rank > kPoseDim)
    return fail(fmt::format("affinity_rank must be in [1, {}], got {}", kPoseDim, affinity_rank));
  if (kmeans_restarts < 1) return fail("kmeans_restarts must be >= 1");
  if (!(explained_variance > 0 && explained_variance <= 1))
    return fail(fmt::format("explained_variance must be in (0, 1], got {}", explained_variance));
  if (!(category_explained_variance > 0 && category_explained_variance <= 1))
    return fail(fmt::format("category_explained_variance must be in (0, 1], got {}", category_explained_variance));
  if (max_bases_per_category < 1 || max_bases_per_category > kPoseDim)
    return fail(fmt::format("max_bases_per_category must be in [1, {}], got {}", kPoseDim, max_bases_per_category));
  if (max_bases_per_node < 1 || max_bases_per_node > kPoseDim)
    return fail(fmt::format("max_bases_per_node must be in [1, {}], got {}", kPoseDim, max_bases_per_node));
  if (threads < 0) return fail("threads must be >= 0");
  if (!(proportion_jitter >= 0 && proportion_jitter <= 0.5))
    return fail(fmt::format("proportion_jitter must be in [0, 0.5], got {}", proportion_jitter));
  if (subtree_per_rig && !skeleton_per_rig) return fail("subtree_per_rig needs skeleton_per_rig");
  return true;
}

std::map<std::string, std::string> TrainOptions::ToMap() const {
  std::map<std::string, std::string> map = {
      {"branch_factor", std::to_string(branch_factor)},
      {"max_depth", std::to_string(max_depth)},
      {"min_node_size", std::to_string(min_node_size)},
      {"min_child_size", std::to_string(min_child_size)},
      {"use_subspace_count", use_subspace_count ? "true" : "false"},
      {"subspace_tau", fmt::format("{}", subspace_tau)},
      {"lrr_lambda", fmt::format("{}", lrr.lambda)},
      {"lrr_rho", fmt::format("{}", lrr.rho)},
      {"lrr_mu_initial", fmt::format("{}", lrr.mu_initial)},
      {"lrr_tolerance", fmt::format("{}", lrr.tolerance)},
      {"lrr_max_iterations", std::to_string(lrr.max_iterations)},
      {"affinity_rank", std::to_string(affinity_rank)},
      {"kmeans_restarts", std::to_string(kmeans_restarts)},
      {"explained_variance", fmt::format("{}", explained_variance)},
      {"max_bases_per_node", std::to_string(max_bases_per_node)},
      {"node_mean_column", node_mean_column ? "true" : "false"},
      {"category_explained_variance", fmt::format("{}", category_explained_variance)},
      {"max_bases_per_category", std::to_string(max_bases_per_category)},
      {"seed", std::to_string(seed)},
      {"proportion_jitter", fmt::format("{}", proportion_jitter)},
      {"skeleton_per_rig", skeleton_per_rig ? "true" : "false"},
  };
  // Options newer than the bundled models are written only when set, so a model trained
  // without them is byte-identical to one trained before they existed.
  if (subtree_per_rig) map["subtree_per_rig"] = "true";
  return map;
}

PoseVector PrepareTrainingPose(const SkeletonNormalizer& skeleton, const JointPositions& joints_in_world) {
  const JointPositions canonical = ToCanonicalFrame(joints_in_world);
  return ToPoseVector(ToCanonicalFrame(skeleton.Normalize(canonical)));
}

NodeBlock MakeBlock(const Eigen::MatrixXd& poses, const PoseVector& global_mean, bool mean_column,
                    double explained_variance, int max_bases) {
  PLCR_CHECK(poses.rows() == kPoseDim && poses.cols() >= 1);
  NodeBlock block;
  block.node_mean = poses.rowwise().mean();
  const Eigen::MatrixXd centred = poses.colwise() - block.node_mean;
  const Eigen::MatrixXd covariance = centred * centred.transpose() / static_cast<double>(poses.cols());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(covariance);
  const Eigen::VectorXd& values = eig.eigenvalues();  // ascending
  const double total = std::max(values.sum(), 0.0);
  int count = 0;
  double explained = 0.0;
  while (count < max_bases && count < kPoseDim) {
    const double v = std::max(values[kPoseDim - 1 - count], 0.0);
    if (v <= 1e-12 * std::max(total, 1e-300)) break;  // nothing left to explain
    explained += v;
    ++count;
    if (total > 0 && explained >= explained_variance * total) break;
  }
  const PoseVector offset = block.node_mean - global_mean;
  const double offset_norm = offset.norm();
  block.has_mean_column = mean_column && offset_norm > 1e-9 * std::max(global_mean.norm(), 1.0);
  const int columns = count + (block.has_mean_column ? 1 : 0);
  if (columns == 0) {
    // A degenerate node (all poses identical and equal to the mean): keep one
    // direction so the block is never empty.
    block.bases = Eigen::MatrixXd::Zero(kPoseDim, 1);
    block.bases.col(0) = eig.eigenvectors().col(kPoseDim - 1);
    block.variances = Eigen::VectorXd::Constant(1, 1e-12);
    return block;
  }
  block.bases.resize(kPoseDim, columns);
  block.variances.resize(columns);
  int c = 0;
  if (block.has_mean_column) {
    block.bases.col(c) = offset / offset_norm;
    block.variances[c] = offset_norm * offset_norm;
    ++c;
  }
  for (int i = 0; i < count; ++i, ++c) {
    Eigen::VectorXd v = eig.eigenvectors().col(kPoseDim - 1 - i);
    // Deterministic sign: largest-magnitude entry positive.
    Eigen::Index arg;
    v.cwiseAbs().maxCoeff(&arg);
    if (v[arg] < 0) v = -v;
    block.bases.col(c) = v.normalized();
    block.variances[c] = std::max(values[kPoseDim - 1 - i], 0.0);
  }
  block.explained_variance = total > 0 ? explained / total : 1.0;
  return block;
}

namespace {

struct NodeWork {
  std::vector<int> members;  // pose indices
};

struct SplitOutcome {
  std::vector<std::vector<int>> children;  // empty = leaf
  LeafReason leaf_reason = LeafReason::kNone;
  double estimated_subspaces = -1.0;
  int lrr_iterations = 0;
  bool lrr_converged = true;
};

SplitOutcome TrySplit(const Eigen::MatrixXd& all_poses, const std::vector<int>& members, int depth, int node_id,
                      const TrainOptions& options) {
  SplitOutcome out;
  const int n = static_cast<int>(members.size());
  if (depth >= options.max_depth) {
    out.leaf_reason = LeafReason::kMaxDepth;
    return out;
  }
  if (n < options.min_node_size) {
    out.leaf_reason = LeafReason::kMinNodeSize;
    return out;
  }
  Eigen::MatrixXd x(kPoseDim, n);
  for (int i = 0; i < n; ++i) x.col(i) = all_poses.col(members[i]);
  const LrrResult lrr = SolveLrr(x, options.lrr);
  out.lrr_iterations = lrr.iterations;
  out.lrr_converged = lrr.converged;
  const Eigen::MatrixXd factor = AffinityFactor(lrr, options.affinity_rank);
  SpectralOptions spectral;
  spectral.num_clusters = options.branch_factor;
  spectral.kmeans_restarts = options.kmeans_restarts;
  spectral.seed = options.seed * 1000003ULL + static_cast<uint64_t>(node_id);
  spectral.subspace_tau = options.subspace_tau;
  const SpectralResult clusters = SpectralCluster(factor, spectral);
  out.estimated_subspaces = clusters.estimated_subspaces;
  if (options.use_subspace_count && clusters.estimated_subspaces_rounded < options.branch_factor) {
    out.leaf_reason = LeafReason::kSubspaceCount;
    return out;
  }
  std::vector<std::vector<int>> children(options.branch_factor);
  for (int i = 0; i < n; ++i) children[clusters.labels[i]].push_back(members[i]);
  for (const auto& c : children)
    if (static_cast<int>(c.size()) < options.min_child_size) {
      out.leaf_reason = LeafReason::kMinChildSize;
      return out;
    }
  // Larger cluster first, so node numbering does not depend on label order.
  std::stable_sort(children.begin(), children.end(),
                   [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() > b.size(); });
  out.children = std::move(children);
  return out;
}

// The phases of TrainModel.

void CheckTrainingInput(const std::vector<JointPositions>& joints_in_world, const TrainOptions& options,
                        const std::vector<std::string>& categories, const std::vector<int>& body_groups) {
  if (!body_groups.empty() && body_groups.size() != joints_in_world.size())
    throw InputError("training data",
                     fmt::format("{} body groups for {} poses", body_groups.size(), joints_in_world.size()));
  if (!categories.empty() && categories.size() != joints_in_world.size())
    throw InputError("training data",
                     fmt::format("{} categories for {} poses", categories.size(), joints_in_world.size()));
  std::string why;
  if (!options.Check(&why)) throw OptionError("train options", why);
  if (joints_in_world.size() < 2) throw InputError("training data", "needs at least 2 poses");
  for (size_t i = 0; i < joints_in_world.size(); ++i)
    if (!joints_in_world[i].allFinite())
      throw InputError("training data", fmt::format("pose {} has non-finite coordinates", i));
}

// Skeleton statistics from the canonical poses (model->skeleton), then the
// normalized poses as columns (each body group normalized to its own mean
// skeleton, bone proportions jittered when options ask).
Eigen::MatrixXd NormalizedTrainingPoses(const std::vector<JointPositions>& joints_in_world, const TrainOptions& options,
                                        const std::vector<int>& body_groups, PoseModel* model) {
  std::vector<JointPositions> canonical(joints_in_world.size());
  for (size_t i = 0; i < joints_in_world.size(); ++i) canonical[i] = ToCanonicalFrame(joints_in_world[i]);
  model->skeleton = SkeletonNormalizer::Fit(canonical);
  const int n = static_cast<int>(joints_in_world.size());
  std::map<int, SkeletonNormalizer> group_skeleton;
  if (!body_groups.empty()) {
    std::map<int, std::vector<JointPositions>> members;
    for (int i = 0; i < n; ++i) members[body_groups[i]].push_back(canonical[i]);
    if (members.size() > 1)
      for (const auto& [group, group_poses] : members) group_skeleton[group] = SkeletonNormalizer::Fit(group_poses);
  }
  Eigen::MatrixXd poses(kPoseDim, n);
  for (int i = 0; i < n; ++i) {
    const SkeletonNormalizer& skeleton = group_skeleton.empty() ? model->skeleton : group_skeleton.at(body_groups[i]);
    JointPositions normalized = ToCanonicalFrame(skeleton.Normalize(canonical[i]));
    if (options.proportion_jitter > 0) {
      std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(i));
      std::normal_distribution<double> normal(0.0, options.proportion_jitter);
      std::array<double, kNumBodyGroups> group_scale;
      for (double& g : group_scale) g = std::exp(normal(rng));
      std::array<double, kNumBones> scale;
      for (int b = 0; b < kNumBones; ++b) scale[b] = group_scale[BodyGroupOfBone(b)];
      normalized = ToCanonicalFrame(ScaleBones(normalized, scale));
    }
    poses.col(i) = ToPoseVector(normalized);
  }
  return poses;
}

// What the progress line of a level reports.
struct LevelStats {
  int poses = 0, splits = 0;
  double estimate_min = 1e300, estimate_max = -1e300;
};

// One level's split outcomes into the tree: each node's estimate and leaf
// reason, the children appended (their members into *members_of); returns
// the next level.
std::vector<int> AddLevelToTree(const std::vector<int>& level, std::vector<SplitOutcome>& outcomes, int depth,
                                PoseModel* model, std::vector<std::vector<int>>* members_of, TrainSummary* summary,
                                LevelStats* stats) {
  std::vector<int> next_level;
  for (size_t k = 0; k < level.size(); ++k) {
    const int id = level[k];
    SplitOutcome& out = outcomes[k];
    stats->poses += model->nodes[id].num_poses;
    model->nodes[id].estimated_subspaces = out.estimated_subspaces;
    if (out.estimated_subspaces >= 0) {
      stats->estimate_min = std::min(stats->estimate_min, out.estimated_subspaces);
      stats->estimate_max = std::max(stats->estimate_max, out.estimated_subspaces);
    }
    summary->lrr_iterations_max = std::max(summary->lrr_iterations_max, out.lrr_iterations);
    if (!out.lrr_converged) ++summary->lrr_not_converged;
    if (out.children.empty()) {
      model->nodes[id].leaf_reason = out.leaf_reason;
      continue;
    }
    ++stats->splits;
    for (auto& child_members : out.children) {
      const int child = static_cast<int>(model->nodes.size());
      PoseTreeNode node;
      node.parent = id;
      node.depth = depth + 1;
      node.num_poses = static_cast<int>(child_members.size());
      model->nodes.push_back(node);
      model->nodes[id].children.push_back(child);
      members_of->push_back(std::move(child_members));
      next_level.push_back(child);
    }
  }
  return next_level;
}

// The root's split into one child per body group (largest first), or an
// empty outcome when there is one group or none.
SplitOutcome SplitByGroup(const std::vector<int>& body_groups) {
  SplitOutcome out;
  std::map<int, std::vector<int>> members;
  for (int i = 0; i < static_cast<int>(body_groups.size()); ++i) members[body_groups[i]].push_back(i);
  if (members.size() < 2) return out;
  for (auto& [group, group_members] : members) out.children.push_back(std::move(group_members));
  std::stable_sort(out.children.begin(), out.children.end(),
                   [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() > b.size(); });
  return out;
}

// The pose tree, breadth-first: nodes are numbered level by level, parents
// first, each level's splits in parallel (the root by rig with
// subtree_per_rig). Returns each node's members.
std::vector<std::vector<int>> GrowPoseTree(const Eigen::MatrixXd& poses, const TrainOptions& options, int threads,
                                           const std::vector<int>& body_groups, const ProgressFn& progress,
                                           PoseModel* model, TrainSummary* summary) {
  const int n = static_cast<int>(poses.cols());
  std::vector<std::vector<int>> members_of;
  model->nodes.push_back(PoseTreeNode{});
  model->nodes[0].num_poses = n;
  members_of.emplace_back(n);
  for (int i = 0; i < n; ++i) members_of[0][i] = i;
  std::vector<int> level = {0};
  for (int depth = 0; !level.empty(); ++depth) {
    Timer level_timer;
    std::vector<SplitOutcome> outcomes(level.size());
    const bool by_rig = depth == 0 && options.subtree_per_rig;
    if (by_rig) outcomes[0] = SplitByGroup(body_groups);
    if (!by_rig || outcomes[0].children.empty())  // one rig (or none): the root splits as any node
      ParallelFor(static_cast<int>(level.size()), threads, [&](int k) {
        const int id = level[k];
        outcomes[k] = TrySplit(poses, members_of[id], depth, id, options);
      });
    LevelStats stats;
    std::vector<int> next_level = AddLevelToTree(level, outcomes, depth, model, &members_of, summary, &stats);
    if (progress)
      progress(fmt::format("depth {}: {} nodes, {} poses, {} split, subspace estimate {}, {:.1f} s", depth,
                           level.size(), stats.poses, stats.splits,
                           stats.estimate_max < 0
                               ? std::string("-")
                               : fmt::format("{:.2f}..{:.2f}", stats.estimate_min, stats.estimate_max),
                           level_timer.Seconds()));
    level = std::move(next_level);
  }
  return members_of;
}

// Every node's block (in parallel), then one block per category.
void FitBlocks(const Eigen::MatrixXd& poses, const std::vector<std::vector<int>>& members_of,
               const std::vector<std::string>& categories, const TrainOptions& options, int threads, PoseModel* model) {
  model->blocks.resize(model->nodes.size());
  ParallelFor(static_cast<int>(model->nodes.size()), threads, [&](int id) {
    const std::vector<int>& members = members_of[id];
    Eigen::MatrixXd x(kPoseDim, members.size());
    for (size_t i = 0; i < members.size(); ++i) x.col(i) = poses.col(members[i]);
    model->blocks[id] = MakeBlock(x, model->global_mean, options.node_mean_column, options.explained_variance,
                                  options.max_bases_per_node);
  });
  std::map<std::string, std::vector<int>> by_category;
  for (size_t i = 0; i < categories.size(); ++i) by_category[categories[i]].push_back(static_cast<int>(i));
  for (const auto& [category, members] : by_category) {
    Eigen::MatrixXd x(kPoseDim, members.size());
    for (size_t i = 0; i < members.size(); ++i) x.col(i) = poses.col(members[i]);
    model->category_blocks.push_back({category, static_cast<int>(members.size()),
                                      MakeBlock(x, model->global_mean, options.node_mean_column,
                                                options.category_explained_variance, options.max_bases_per_category)});
  }
}

// The tree's shape into the summary: counts per depth, leaf reasons, each pose's leaf.
void SummarizeTree(const PoseModel& model, const std::vector<std::vector<int>>& members_of, int n,
                   TrainSummary* summary) {
  summary->num_nodes = model.NumNodes();
  summary->num_leaves = model.NumLeaves();
  summary->depth = model.Depth();
  summary->num_bases = model.NumBases();
  summary->nodes_per_depth.assign(summary->depth + 1, 0);
  summary->leaves_per_depth.assign(summary->depth + 1, 0);
  for (const PoseTreeNode& node : model.nodes) {
    ++summary->nodes_per_depth[node.depth];
    if (node.children.empty()) {
      ++summary->leaves_per_depth[node.depth];
      ++summary->leaf_reasons[node.leaf_reason];
    }
  }
  summary->leaf_of_pose.assign(n, -1);
  for (int id = 0; id < model.NumNodes(); ++id)
    if (model.nodes[id].children.empty())
      for (int i : members_of[id]) summary->leaf_of_pose[i] = id;
}

}  // namespace

PoseModel TrainModel(const std::vector<JointPositions>& joints_in_world, const TrainOptions& options,
                     TrainSummary* summary_out, const ProgressFn& progress, const std::vector<std::string>& categories,
                     const std::vector<int>& body_groups) {
  CheckTrainingInput(joints_in_world, options, categories, body_groups);
  Timer total_timer;
  TrainSummary summary;
  PoseModel model;
  model.training_options = options.ToMap();
  const Eigen::MatrixXd poses = NormalizedTrainingPoses(joints_in_world, options, body_groups, &model);
  const int n = static_cast<int>(joints_in_world.size());
  model.global_mean = poses.rowwise().mean();
  summary.num_poses = n;

  const int threads = ResolveThreads(options.threads);
  Timer cluster_timer;
  const std::vector<std::vector<int>> members_of =
      GrowPoseTree(poses, options, threads, body_groups, progress, &model, &summary);
  summary.cluster_seconds = cluster_timer.Seconds();

  Timer blocks_timer;
  FitBlocks(poses, members_of, categories, options, threads, &model);
  summary.blocks_seconds = blocks_timer.Seconds();

  const std::string invalid = model.Validate();
  PLCR_CHECK_MSG(invalid.empty(), invalid);
  SummarizeTree(model, members_of, n, &summary);
  summary.total_seconds = total_timer.Seconds();
  if (summary_out) *summary_out = summary;
  return model;
}

}  // namespace plcr
