// ReconstructionModel (reconstruct.h): the model's dictionaries, node
// distances and the tree's probabilistic PCA density.
#include "reconstruct/reconstruct.h"
#include "util/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace plcr {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A node block has at most its mean column and 54 components (internal/pmp_linear_algebra.h).
constexpr int kMaxBlock = kPoseDim + 1;

Dictionary MakeDictionary(const std::vector<const NodeBlock*>& blocks) {
  Dictionary d;
  int total = 0;
  for (const NodeBlock* b : blocks) total += static_cast<int>(b->bases.cols());
  d.bases.resize(kPoseDim, total);
  d.variances.resize(total);
  d.group_begin.push_back(0);
  int at = 0;
  for (size_t g = 0; g < blocks.size(); ++g) {
    const NodeBlock& b = *blocks[g];
    d.bases.middleCols(at, b.bases.cols()) = b.bases;
    d.variances.segment(at, b.bases.cols()) = b.variances;
    for (Eigen::Index c = 0; c < b.bases.cols(); ++c) d.group_of_basis.push_back(static_cast<int>(g));
    at += static_cast<int>(b.bases.cols());
    d.group_begin.push_back(at);
  }
  return d;
}

}  // namespace

ReconstructionModel::ReconstructionModel(PoseModel model) : model_(std::move(model)) {
  std::vector<const NodeBlock*> blocks;
  for (const NodeBlock& b : model_.blocks) blocks.push_back(&b);
  for (const CategoryBlock& c : model_.category_blocks) blocks.push_back(&c.block);
  for (const NodeBlock* b : blocks)
    if (b->bases.rows() != kPoseDim || b->bases.cols() > kMaxBlock)
      throw InputError("model", fmt::format("a block of {} x {} bases; at most {} x {} are supported", b->bases.rows(),
                                            b->bases.cols(), kPoseDim, kMaxBlock));
  blocks.resize(model_.blocks.size());
  tree_ = MakeDictionary(blocks);
  blocks.clear();
  for (const CategoryBlock& c : model_.category_blocks) blocks.push_back(&c.block);
  if (!blocks.empty()) categories_ = MakeDictionary(blocks);
  const int m = model_.NumNodes();
  distance_.resize(static_cast<size_t>(m) * m);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) distance_[a * m + b] = model_.NodeDistance(a, b);
  sum_squared_bone_length_ = model_.skeleton.SumSquaredBoneLength();
  int columns = 0;
  for (const NodeBlock& b : model_.blocks) columns += static_cast<int>(b.bases.cols()) - (b.has_mean_column ? 1 : 0);
  const int nodes = static_cast<int>(model_.blocks.size());
  density_components_.resize(kPoseDim, columns);
  density_inverse_variances_.resize(columns);
  density_means_.resize(kPoseDim, nodes);
  density_mean_norm2_.resize(nodes);
  density_begin_.assign(1, 0);
  for (int node = 0; node < nodes; ++node) {
    const NodeBlock& b = model_.blocks[node];
    const int k = static_cast<int>(b.bases.cols()) - (b.has_mean_column ? 1 : 0);
    const int at = density_begin_.back();
    density_components_.middleCols(at, k) = b.bases.rightCols(k);
    const Eigen::VectorXd variances = b.variances.tail(k).cwiseMax(1e-12);
    density_inverse_variances_.segment(at, k) = variances.cwiseInverse();
    density_means_.col(node) = b.node_mean;
    density_mean_norm2_[node] = b.node_mean.squaredNorm();
    // The explained share fixes the node's total variance, and so what is left per remaining direction.
    const double explained = std::clamp(b.explained_variance, 1e-6, 1.0);
    const double total = variances.sum() / explained;
    const double residual =
        std::max(total * (1 - explained) / std::max(1, kPoseDim - k), 1e-6 * std::max(total, 1e-12));
    density_inverse_residual_.push_back(1 / residual);
    density_log_normalizer_.push_back(variances.array().log().sum() + (kPoseDim - k) * std::log(residual));
    density_begin_.push_back(at + k);
  }
  density_component_of_mean_.resize(columns);
  for (int node = 0; node < nodes; ++node)
    for (int j = density_begin_[node]; j < density_begin_[node + 1]; ++j)
      density_component_of_mean_[j] = density_components_.col(j).dot(density_means_.col(node));
}

double ReconstructionModel::TreeNegLogDensity(const PoseVector& pose) const {
  // Per node: offset = pose - mean, c = P^T offset, and
  // |offset|^2 - |c|^2 is the part outside the components.
  const Eigen::VectorXd c = density_components_.transpose() * pose - density_component_of_mean_;
  const Eigen::VectorXd pose_dot_mean = density_means_.transpose() * pose;
  const double pose_norm2 = pose.squaredNorm();
  double best = kInf;
  for (size_t node = 0; node + 1 < density_begin_.size(); ++node) {
    double inside = 0, weighted = 0;
    for (int j = density_begin_[node]; j < density_begin_[node + 1]; ++j) {
      inside += c[j] * c[j];
      weighted += c[j] * c[j] * density_inverse_variances_[j];
    }
    const double offset2 = pose_norm2 - 2 * pose_dot_mean[node] + density_mean_norm2_[node];
    best = std::min(best, weighted + std::max(offset2 - inside, 0.0) * density_inverse_residual_[node] +
                              density_log_normalizer_[node]);
  }
  return best;
}

double ReconstructionModel::BoneLengthDeviation(const JointPositions& joints) const {
  const auto& lengths = model_.skeleton.mean_bone_length();
  double deviation = 0;
  for (const Bone& bone : Bones()) {
    const double d = (joints.col(bone.child) - joints.col(bone.parent)).norm() - lengths[bone.child - 1];
    deviation += d * d;
  }
  return std::sqrt(deviation / std::max(sum_squared_bone_length_, 1e-300));
}

}  // namespace plcr
