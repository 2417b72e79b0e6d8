#include "model/train.h"
#include "skeleton/synthetic.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

namespace plcr {
namespace {

std::vector<JointPositions> ThreeFamilies(int n_each, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<JointPositions> poses;
  for (SyntheticFamily f : {SyntheticFamily::kWalk, SyntheticFamily::kJump, SyntheticFamily::kPunch}) {
    const auto some = SyntheticMotion(f, n_each, rng);
    poses.insert(poses.end(), some.begin(), some.end());
  }
  return poses;
}

TrainOptions SmallTreeOptions() {
  TrainOptions o;
  o.max_depth = 4;
  o.min_node_size = 40;
  o.min_child_size = 10;
  o.threads = 2;
  return o;
}

TEST(Train, TreeInvariants) {
  const std::vector<JointPositions> poses = ThreeFamilies(150, 1);
  const TrainOptions options = SmallTreeOptions();
  TrainSummary summary;
  const PoseModel model = TrainModel(poses, options, &summary);
  EXPECT_EQ(model.Validate(), "");
  ASSERT_GT(model.NumNodes(), 1) << "the root was never split";
  EXPECT_LE(model.Depth(), options.max_depth);
  EXPECT_EQ(model.nodes[0].num_poses, 450);
  for (int i = 0; i < model.NumNodes(); ++i) {
    const PoseTreeNode& node = model.nodes[i];
    // K children or none.
    EXPECT_TRUE(node.children.empty() || static_cast<int>(node.children.size()) == options.branch_factor) << i;
    if (node.children.empty()) {
      EXPECT_NE(node.leaf_reason, LeafReason::kNone) << i;
    }
    for (int c : node.children) EXPECT_GE(model.nodes[c].num_poses, options.min_child_size);
    if (node.depth == options.max_depth) {
      EXPECT_TRUE(node.children.empty());
    }
    // Block shapes: 54 rows, at most max_bases PCs plus the mean column (not at the root).
    const NodeBlock& block = model.blocks[i];
    EXPECT_EQ(block.bases.rows(), kPoseDim);
    EXPECT_EQ(block.has_mean_column, i != 0);
    const int pcs = static_cast<int>(block.bases.cols()) - (block.has_mean_column ? 1 : 0);
    EXPECT_GE(pcs, 1);
    EXPECT_LE(pcs, options.max_bases_per_node);
    EXPECT_TRUE(pcs == options.max_bases_per_node || block.explained_variance >= options.explained_variance - 1e-12)
        << "node " << i << " explains " << block.explained_variance;
    // PCs orthonormal.
    const Eigen::MatrixXd pc = block.bases.rightCols(pcs);
    EXPECT_LT((pc.transpose() * pc - Eigen::MatrixXd::Identity(pcs, pcs)).cwiseAbs().maxCoeff(), 1e-9);
  }
  // Every pose in exactly one leaf, and leaf counts add up.
  ASSERT_EQ(summary.leaf_of_pose.size(), poses.size());
  std::vector<int> count(model.NumNodes(), 0);
  for (int leaf : summary.leaf_of_pose) {
    ASSERT_GE(leaf, 0);
    EXPECT_TRUE(model.nodes[leaf].children.empty());
    ++count[leaf];
  }
  for (int i = 0; i < model.NumNodes(); ++i)
    if (model.nodes[i].children.empty()) {
      EXPECT_EQ(count[i], model.nodes[i].num_poses);
    }
}

TEST(Train, DeterministicForASeed) {
  const std::vector<JointPositions> poses = ThreeFamilies(80, 2);
  TrainOptions options = SmallTreeOptions();
  const PoseModel a = TrainModel(poses, options);
  options.threads = 1;
  const PoseModel b = TrainModel(poses, options);
  ASSERT_EQ(a.NumNodes(), b.NumNodes());
  for (int i = 0; i < a.NumNodes(); ++i) {
    EXPECT_EQ(a.nodes[i].num_poses, b.nodes[i].num_poses);
    EXPECT_EQ(a.blocks[i].bases, b.blocks[i].bases);
  }
}

TEST(Train, FirstSplitSeparatesMotionFamilies) {
  // Walk-like poses and jump-like poses lie near different subspaces: the two
  // children of the root should be nearly pure.
  std::mt19937_64 rng(4);
  std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 150, rng);
  const auto jumps = SyntheticMotion(SyntheticFamily::kPunch, 150, rng);
  poses.insert(poses.end(), jumps.begin(), jumps.end());
  TrainOptions options = SmallTreeOptions();
  options.max_depth = 1;
  TrainSummary summary;
  const PoseModel model = TrainModel(poses, options, &summary);
  ASSERT_EQ(model.NumNodes(), 3);
  int agree = 0;
  for (int i = 0; i < 300; ++i) agree += (summary.leaf_of_pose[i] == 1) == (i < 150);
  const double purity = std::max(agree, 300 - agree) / 300.0;
  EXPECT_GE(purity, 0.9);
}

TEST(Train, SubtreePerRigKeepsEachRigsPosesBelowItsOwnChild) {
  const std::vector<JointPositions> poses = ThreeFamilies(100, 5);
  std::vector<int> rigs(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) rigs[i] = i % 3 == 0 ? 7 : 2;  // rig 2 has twice the poses, every family
  TrainOptions options = SmallTreeOptions();
  options.skeleton_per_rig = true;
  options.subtree_per_rig = true;
  TrainSummary summary;
  const PoseModel model = TrainModel(poses, options, &summary, nullptr, {}, rigs);
  ASSERT_EQ(model.nodes[0].children.size(), 2u);
  const int big = model.nodes[0].children[0], small = model.nodes[0].children[1];
  EXPECT_EQ(model.nodes[big].num_poses, 200);  // the larger rig first
  EXPECT_EQ(model.nodes[small].num_poses, 100);
  EXPECT_FALSE(model.nodes[big].children.empty());  // each rig's subtree is clustered on
  EXPECT_EQ(model.training_options.at("subtree_per_rig"), "true");
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::vector<int> path = model.PathFromRoot(summary.leaf_of_pose[i]);
    ASSERT_GE(path.size(), 2u);
    EXPECT_EQ(path[1], rigs[i] == 2 ? big : small) << "pose " << i;
  }
  // Without it the rigs share nodes below the root (and the option is not written).
  options.subtree_per_rig = false;
  TrainSummary mixed_summary;
  const PoseModel mixed = TrainModel(poses, options, &mixed_summary, nullptr, {}, rigs);
  EXPECT_EQ(mixed.training_options.count("subtree_per_rig"), 0u);
  std::set<int> rigs_in_first_child;
  for (size_t i = 0; i < poses.size(); ++i)
    if (mixed.PathFromRoot(mixed_summary.leaf_of_pose[i])[1] == mixed.nodes[0].children[0])
      rigs_in_first_child.insert(rigs[i]);
  EXPECT_EQ(rigs_in_first_child.size(), 2u);
  // One rig: the same tree as without the option; and it needs the per-rig skeletons.
  const std::vector<int> one(poses.size(), 0);
  TrainOptions plain = SmallTreeOptions();
  plain.skeleton_per_rig = true;
  TrainOptions subtrees = plain;
  subtrees.subtree_per_rig = true;
  const PoseModel a = TrainModel(poses, plain, nullptr, nullptr, {}, one);
  const PoseModel b = TrainModel(poses, subtrees, nullptr, nullptr, {}, one);
  ASSERT_EQ(a.NumNodes(), b.NumNodes());
  for (int n = 0; n < a.NumNodes(); ++n) EXPECT_EQ(a.nodes[n].num_poses, b.nodes[n].num_poses) << "node " << n;
  options.skeleton_per_rig = false;
  options.subtree_per_rig = true;
  std::string why;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_NE(why.find("skeleton_per_rig"), std::string::npos) << why;
}

TEST(Train, NodeDistanceAndPath) {
  const PoseModel model = TrainModel(ThreeFamilies(100, 3), SmallTreeOptions());
  ASSERT_GE(model.NumNodes(), 3);
  EXPECT_EQ(model.NodeDistance(0, 0), 0);
  EXPECT_EQ(model.NodeDistance(1, 2), 2);  // siblings
  for (int i = 0; i < model.NumNodes(); ++i) {
    const std::vector<int> path = model.PathFromRoot(i);
    EXPECT_EQ(path.front(), 0);
    EXPECT_EQ(path.back(), i);
    EXPECT_EQ(static_cast<int>(path.size()), model.nodes[i].depth + 1);
    EXPECT_EQ(model.NodeDistance(0, i), model.nodes[i].depth);
  }
}

TEST(Train, OptionsCheck) {
  TrainOptions o;
  std::string why;
  EXPECT_TRUE(o.Check(&why)) << why;
  o.branch_factor = 1;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("branch factor"), std::string::npos);
  o = TrainOptions{};
  o.explained_variance = 1.5;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("explained_variance"), std::string::npos);
}

}  // namespace
}  // namespace plcr
