// Internal to src/reconstruct (included by reconstruct.cc and pmp_solver.cc only): the
// projected matching pursuit of one frame (paper Sec. 3.4, Algorithm 1): the
// anchor scores, the runs from an anchor or anchor-free, the camera and
// coefficient alternation.
#pragma once

#include "reconstruct/constrained_lsq.h"
#include "internal/pmp_linear_algebra.h"

namespace plcr::pmp {

struct Solver {
  const ReconstructOptions& options;
  const ReconstructionModel& model;
  const Observation& observation;
  const Frame& frame;
  const Dictionary& dictionary;
  double prior_scale2 = 0;  // beta * s0^2
  // Per basis, filled per group on first use: the centred weighted Gram of
  // its observed joints, G = sum_l w_l (b_l - c)(b_l - c)^T with c their
  // weighted mean, as xx yy zz xy xz yz. It depends on the weights only, and
  // |c(M b)|^2 = <M^T M, G> at any camera M.
  mutable Eigen::Matrix<double, 6, Eigen::Dynamic> gram =
      Eigen::Matrix<double, 6, Eigen::Dynamic>(6, dictionary.bases.cols());
  mutable std::vector<Eigen::Vector3d> centroid = std::vector<Eigen::Vector3d>(dictionary.bases.cols());
  mutable std::vector<char> gram_ready = std::vector<char>(dictionary.NumGroups(), 0);

  void EnsureAllGrams() const {
    for (int group = 0; group < dictionary.NumGroups(); ++group) EnsureGram(group);
  }

  void EnsureGram(int group) const {
    if (gram_ready[group]) return;
    gram_ready[group] = 1;
    const int n = static_cast<int>(frame.joints.size());
    for (int j = dictionary.group_begin[group]; j < dictionary.group_begin[group + 1]; ++j) {
      const double* b = dictionary.bases.data() + static_cast<Eigen::Index>(kPoseDim) * j;
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int i = 0; i < n; ++i)
        c += frame.sqrt_weight[i] * frame.sqrt_weight[i] * Eigen::Map<const Eigen::Vector3d>(b + 3 * frame.joints[i]);
      c /= frame.total_weight;
      centroid[j] = c;
      std::array<double, 6> g{};
      for (int i = 0; i < n; ++i) {
        const double w = frame.sqrt_weight[i] * frame.sqrt_weight[i];
        const double* p = b + 3 * frame.joints[i];
        const double x = p[0] - c.x(), y = p[1] - c.y(), z = p[2] - c.z();
        g[0] += w * x * x;
        g[1] += w * y * y;
        g[2] += w * z * z;
        g[3] += w * x * y;
        g[4] += w * x * z;
        g[5] += w * y * z;
      }
      gram.col(j) = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(g.data());
    }
  }

  // The symmetrized centred weighted cross Gram of two bases whose groups
  // have their Gram (EnsureGram): (G_ab + G_ab^T) / 2, xx yy zz xy xz yz,
  // with c(M b_a) . c(M b_b) = <M^T M, G_ab>.
  std::array<double, 6> CrossGram(int a, int b) const {
    const double* pa = dictionary.bases.data() + static_cast<Eigen::Index>(kPoseDim) * a;
    const double* pb = dictionary.bases.data() + static_cast<Eigen::Index>(kPoseDim) * b;
    Eigen::Matrix3d g = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < frame.joints.size(); ++i) {
      const double w = frame.sqrt_weight[i] * frame.sqrt_weight[i];
      const Eigen::Vector3d x = Eigen::Map<const Eigen::Vector3d>(pa + 3 * frame.joints[i]) - centroid[a];
      const Eigen::Vector3d y = Eigen::Map<const Eigen::Vector3d>(pb + 3 * frame.joints[i]) - centroid[b];
      g.noalias() += w * x * y.transpose();
    }
    return {g(0, 0), g(1, 1), g(2, 2), 0.5 * (g(0, 1) + g(1, 0)), 0.5 * (g(0, 2) + g(2, 0)), 0.5 * (g(1, 2) + g(2, 1))};
  }

  // FitCamera (FitCameraFixedScale when freeze_scale) on the observed joints
  // x = CentredJoints(pose), with the frame's centred target as the 2D side;
  // the translation is left as it was (Solve sets T at the end).
  bool RefitCamera(const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints>& x, double frozen_scale,
                   WeakPerspectiveCamera* camera) const {
    const auto target2 =
        Eigen::Map<const Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kNumJoints>>(frame.target.data(), 2, x.cols());
    const Eigen::Matrix3d jj = x.lazyProduct(x.transpose());
    const Eigen::Matrix<double, 2, 3> pj = target2.lazyProduct(x.transpose());
    double scale;
    Eigen::Matrix3d rotation;
    if (!CameraFromMoments(jj, pj, &scale, &rotation)) return false;
    camera->scale = options.freeze_scale ? frozen_scale : scale;
    camera->rotation = rotation;
    return true;
  }

  SmallVector PriorOf(const int* bases, int count) const {
    SmallVector p = SmallVector::Zero(count);
    if (options.prior_weight > 0)
      for (int k = 0; k < count; ++k) p[k] = prior_scale2 / std::max(dictionary.variances[bases[k]], 1e-12);
    return p;
  }
  SmallVector PriorOf(const std::vector<int>& bases) const {
    return PriorOf(bases.data(), static_cast<int>(bases.size()));
  }

  // Score of one node's block at a camera (Eq. 3), lower is better.
  double NodeScore(int node, const Eigen::Matrix<double, 2, 3>& m, const TargetVector& y,
                   SmallVector* coefficients = nullptr) const {
    const int begin = dictionary.group_begin[node], end = dictionary.group_begin[node + 1];
    std::array<int, kMaxBlock> bases{};
    for (int j = begin; j < end; ++j) bases[j - begin] = j;
    ProjectedBases a;
    ProjectBases(frame, m, dictionary, bases.data(), end - begin, &a);
    const SmallVector prior = PriorOf(bases.data(), end - begin);
    double objective = 0;
    SmallMatrix ata;
    const SmallVector w = SolveRidge(a, y, prior, &objective, &ata);
    if (coefficients) *coefficients = w;
    if (options.anchor_score == AnchorScore::kReprojection) return objective;
    // Gaussian marginal likelihood (negative log, up to constants).
    const double s2 = prior_scale2;
    SmallMatrix k = SmallMatrix::Identity(a.cols(), a.cols());
    const SmallVector root_var = prior.cwiseInverse().cwiseSqrt() * std::sqrt(s2);  // sqrt(var_j)
    k += root_var.asDiagonal() * ata * root_var.asDiagonal() / s2;
    const Eigen::LLT<SmallMatrix> llt(k);
    double logdet = 0;
    for (Eigen::Index i = 0; i < k.rows(); ++i) logdet += 2 * std::log(llt.matrixL()(i, i));
    return objective / s2 + logdet;
  }

  // A node's score after fitting the camera to its block: `iterations`
  // alternations of the block's ridge fit and the camera fit (scale frozen
  // as in Solve when freeze_scale), starting from *camera.
  double RefinedNodeScore(int node, int iterations, WeakPerspectiveCamera* camera) const {
    const PoseVector& mean = model.model().global_mean;
    const int begin = dictionary.group_begin[node], end = dictionary.group_begin[node + 1];
    const double frozen_scale = camera->scale;
    for (int it = 0; it < iterations; ++it) {
      const Eigen::Matrix<double, 2, 3> m = camera->Projection();
      SmallVector w;
      NodeScore(node, m, frame.target - ProjectColumns(m, frame.centred_mean), &w);
      PoseVector pose = mean;
      for (int j = begin; j < end; ++j) pose += w[j - begin] * dictionary.Basis(j);
      if (!RefitCamera(CentredJoints(frame, pose), frozen_scale, camera)) break;
    }
    const Eigen::Matrix<double, 2, 3> m = camera->Projection();
    return NodeScore(node, m, frame.target - ProjectColumns(m, frame.centred_mean));
  }

  // Anchor search (Sec. 3.3): every node examined with its score, best
  // first; `path` gets the top-down path (or the best node's path).
  std::vector<std::pair<double, int>> ScoreAnchors(const Eigen::Matrix<double, 2, 3>& m, const TargetVector& y,
                                                   const WarmStart* warm, std::vector<int>* path) const {
    const PoseModel& pm = model.model();
    std::vector<std::pair<double, int>> scored;
    auto consider = [&](int node) {
      const double s = NodeScore(node, m, y);
      scored.emplace_back(s, node);
      return s;
    };
    path->clear();
    const bool warm_anchor = warm && warm->anchor_node >= 0 && warm->anchor_node < pm.NumNodes();
    if (warm_anchor || options.anchor_search == AnchorSearch::kAllNodes) {
      for (int node = 0; node < pm.NumNodes(); ++node)
        if (!warm_anchor || model.NodeDistance(node, warm->anchor_node) <= options.locality_max_distance)
          consider(node);
    } else {
      int node = 0;
      consider(0);
      path->push_back(0);
      while (!pm.nodes[node].children.empty()) {
        int next = -1;
        double next_score = kInf;
        for (int child : pm.nodes[node].children) {
          const double s = consider(child);
          if (s < next_score) {
            next_score = s;
            next = child;
          }
        }
        if (next < 0) break;  // no child has a finite score
        node = next;
        path->push_back(node);
      }
      // The anchor is picked on the path only (step 4).
      std::vector<std::pair<double, int>> on_path;
      for (const auto& sn : scored)
        if (std::find(path->begin(), path->end(), sn.second) != path->end()) on_path.push_back(sn);
      scored = std::move(on_path);
    }
    std::stable_sort(scored.begin(), scored.end());
    if (path->empty() && !scored.empty()) *path = pm.PathFromRoot(scored.front().second);
    return scored;
  }

  // Coefficients for the selected bases at camera m.
  SmallVector SolveCoefficients(const ProjectedBases& a, const TargetVector& y, const std::vector<int>& bases) const {
    const SmallVector prior = PriorOf(bases);
    if (!options.limb_constraint) return SolveRidge(a, y, prior);
    // sum over bones |(B_c - B_p) w + m_c - m_p|^2 = alpha^2.
    const Eigen::Index k = static_cast<Eigen::Index>(bases.size());
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(k, k);
    Eigen::VectorXd d = Eigen::VectorXd::Zero(k);
    double e = 0;
    const PoseVector& mean = model.model().global_mean;
    for (const Bone& bone : Bones()) {
      Eigen::MatrixXd delta(3, k);
      for (Eigen::Index j = 0; j < k; ++j)
        delta.col(j) = dictionary.bases.col(bases[j]).segment<3>(3 * bone.child) -
                       dictionary.bases.col(bases[j]).segment<3>(3 * bone.parent);
      const Eigen::Vector3d mean_delta = mean.segment<3>(3 * bone.child) - mean.segment<3>(3 * bone.parent);
      c += delta.transpose() * delta;
      d += delta.transpose() * mean_delta;
      e += mean_delta.squaredNorm();
    }
    Eigen::MatrixXd a_aug = a;
    Eigen::VectorXd y_aug = y;
    if (options.prior_weight > 0) {
      a_aug.conservativeResize(a.rows() + k, k);
      y_aug.conservativeResize(y.size() + k);
      a_aug.bottomRows(k) = prior.cwiseSqrt().asDiagonal();
      y_aug.tail(k).setZero();
    }
    Eigen::VectorXd w;
    if (LeastSquaresOnEllipsoid(a_aug, y_aug, c, d, e, model.sum_squared_bone_length(), &w)) return w;
    return SolveRidge(a, y, prior);
  }

  struct Run {
    ReconstructResult result;
    double objective = kInf;  // final ridge objective (the reprojection error without a prior)
  };

  // One PMP run from a camera, around `anchor` (-1 for the anchor-free
  // methods; first_rank > 0: an anchor-free run that begins with the
  // first_rank-th best basis). In pmp_solver.cc.
  Run Solve(const WeakPerspectiveCamera& initial, int anchor, const std::vector<int>& path, int first_rank = 0) const;
};

}  // namespace plcr::pmp
