// Writes the small model files of the model fuzzers' seed corpus
// (fuzz/corpus/model/): two hand-built models (a root alone; a root with two
// children and a category block) and one trained on synthetic poses with a
// shallow tree and few bases. Each is a few KiB, where models/default.plcr is
// ~440 KiB. Rerun when the model format changes:
//   cmake --build build --target plcr_fuzz_make_model_seeds
//   build/plcr_fuzz_make_model_seeds fuzz/corpus/model
#include "io/model_file.h"
#include "model/train.h"
#include "skeleton/synthetic.h"
#include "util/file.h"

#include <cstdio>
#include <random>
#include <string>

namespace {

using namespace plcr;

NodeBlock UnitBlock(int cols, bool mean_column, double shift) {
  NodeBlock b;
  b.bases = Eigen::MatrixXd::Zero(kPoseDim, cols);
  for (int c = 0; c < cols; ++c) b.bases(c % kPoseDim, c) = 1.0;
  b.variances = Eigen::VectorXd::Constant(cols, 2.0 + shift);
  b.has_mean_column = mean_column;
  b.node_mean = PoseVector::Constant(shift);
  b.explained_variance = 0.5;
  return b;
}

SkeletonNormalizer UnitSkeleton() {
  std::array<double, kNumBones> lengths;
  std::array<Eigen::Vector3d, kNumBones> directions;
  for (int b = 0; b < kNumBones; ++b) {
    lengths[b] = 10.0 + b;
    directions[b] =
        SkeletonNormalizer::IsRigidBone(b + 1) ? Eigen::Vector3d(Eigen::Vector3d::UnitY()) : Eigen::Vector3d::Zero();
  }
  return SkeletonNormalizer(lengths, directions);
}

PoseModel RootOnly() {
  PoseModel m;
  m.skeleton = UnitSkeleton();
  m.nodes.resize(1);
  m.nodes[0].num_poses = 3;
  m.nodes[0].leaf_reason = LeafReason::kMaxDepth;
  m.blocks = {UnitBlock(1, false, 0.0)};
  m.training_options = {{"max_depth", "0"}};
  m.data.num_trials = 1;
  m.data.num_poses = 3;
  m.data.trials = {"t_01"};
  m.data.poses_per_category = {{"walking", 3}};
  return m;
}

PoseModel SmallTree() {
  PoseModel m;
  m.skeleton = UnitSkeleton();
  m.nodes.resize(3);
  m.nodes[0].children = {1, 2};
  m.nodes[0].num_poses = 5;
  m.nodes[0].estimated_subspaces = 2.0;
  for (int i = 1; i <= 2; ++i) {
    m.nodes[i].parent = 0;
    m.nodes[i].depth = 1;
    m.nodes[i].num_poses = i == 1 ? 2 : 3;
    m.nodes[i].leaf_reason = i == 1 ? LeafReason::kMinNodeSize : LeafReason::kMaxDepth;
  }
  m.blocks = {UnitBlock(2, true, 0.0), UnitBlock(1, true, 1.0), UnitBlock(3, false, -1.0)};
  CategoryBlock c;
  c.category = "jumping";
  c.num_poses = 5;
  c.block = UnitBlock(2, false, 0.5);
  m.category_blocks = {c};
  m.training_options = {{"branch_factor", "2"}, {"max_depth", "1"}};
  m.data.num_trials = 2;
  m.data.num_poses = 5;
  m.data.stride = 4;
  m.data.poses_per_category = {{"jumping", 5}};
  m.data.trials = {"j_01", "j_02"};
  return m;
}

PoseModel Trained() {
  std::mt19937_64 rng(5);
  std::vector<JointPositions> poses = SyntheticMotion(SyntheticFamily::kWalk, 60, rng);
  const auto more = SyntheticMotion(SyntheticFamily::kJump, 60, rng);
  poses.insert(poses.end(), more.begin(), more.end());
  TrainOptions options;
  options.max_depth = 2;
  options.min_node_size = 20;
  options.max_bases_per_node = 2;
  options.max_bases_per_category = 2;
  options.threads = 1;
  std::vector<std::string> categories(60, "walking");
  categories.resize(120, "jumping");
  PoseModel m = TrainModel(poses, options, nullptr, nullptr, categories);
  m.data.num_poses = 120;
  m.data.num_trials = 2;
  m.data.stride = 1;
  m.data.poses_per_category = {{"walking", 60}, {"jumping", 60}};
  m.data.trials = {"w_01", "j_01"};
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR (e.g. fuzz/corpus/model)\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const std::pair<const char*, PoseModel> models[] = {
      {"root_only.plcr", RootOnly()}, {"small_tree.plcr", SmallTree()}, {"trained_depth2.plcr", Trained()}};
  for (const auto& [name, model] : models) {
    const std::string bytes = SerializeModel(model);
    DeserializeModel(bytes, name);  // the seeds must be valid models
    WriteFileAtomically(dir + "/" + name, bytes);
    std::printf("%s/%s: %zu bytes, %d nodes\n", dir.c_str(), name, bytes.size(), model.NumNodes());
  }
  return 0;
}
