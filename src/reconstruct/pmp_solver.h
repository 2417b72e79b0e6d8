// Internal to src/reconstruct (included by reconstruct.cc only): the
// projected matching pursuit of one frame (paper Sec. 3.4, Algorithm 1): the
// anchor scores, the runs from an anchor or anchor-free, the camera and
// coefficient alternation.
#pragma once

#include "reconstruct/constrained_lsq.h"
#include "reconstruct/pmp_linear_algebra.h"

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
  mutable Eigen::Matrix<double, 6, Eigen::Dynamic> gram = Eigen::Matrix<double, 6, Eigen::Dynamic>(6, dictionary.bases.cols());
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
        if (!warm_anchor || model.NodeDistance(node, warm->anchor_node) <= options.locality_max_distance) consider(node);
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

  // One PMP run from a camera, around `anchor` (-1 for the anchor-free methods).
  Run Solve(const WeakPerspectiveCamera& initial, int anchor, const std::vector<int>& path, int first_rank = 0) const {
    Run run;
    ReconstructResult& r = run.result;
    WeakPerspectiveCamera camera = initial;
    const double frozen_scale = initial.scale;
    const PoseModel& pm = model.model();
    const PoseVector& mean = pm.global_mean;
    const bool ramakrishna = options.method == ReconstructMethod::kRamakrishna;
    Eigen::Matrix<double, 2, 3> m = camera.Projection();
    TargetVector y = frame.target - ProjectCentred(frame, m, mean);

    // Candidate groups (nodes) with their locality penalty (Eq. 5), and
    // their columns as contiguous ranges of the dictionary.
    const bool local = options.method == ReconstructMethod::kPlcr && anchor >= 0;
    if (local) {
      r.anchor_node = anchor;
      r.anchor_path = path;
      r.anchor_depth = pm.nodes[r.anchor_node].depth;
    }
    // The penalty depends on the tree distance only: groups at one distance
    // share a class (the anchor-free runs have one class, penalty 0).
    std::vector<int> groups, group_class;
    std::vector<double> class_penalty(local ? options.locality_max_distance + 1 : 1, 0.0);
    if (local)
      for (int dist = 0; dist <= options.locality_max_distance; ++dist)
        class_penalty[dist] = options.locality_weight * std::exp(dist / options.locality_sigma);
    std::vector<std::pair<int, int>> ranges;
    for (int g = 0; g < dictionary.NumGroups(); ++g) {
      int cls = 0;
      if (local) {
        cls = model.NodeDistance(g, r.anchor_node);
        if (cls > options.locality_max_distance) continue;
      }
      groups.push_back(g);
      group_class.push_back(cls);
      EnsureGram(g);
      const int begin = dictionary.group_begin[g], end = dictionary.group_begin[g + 1];
      if (!ranges.empty() && ranges.back().second == begin)
        ranges.back().second = end;
      else
        ranges.emplace_back(begin, end);
    }
    Eigen::VectorXd dots(dictionary.bases.cols()), norms2(dictionary.bases.cols());
    struct ClassBest {
      int pick = -1;  // the class's best basis so far
      double dot2 = 0, norm2 = 1;
    };
    std::vector<ClassBest> class_best;
    // The cross Grams of the selected bases (lower triangle, row-major
    // packed: entry (i, j <= i) at i (i + 1) / 2 + j) and their prior.
    std::vector<std::array<double, 6>> cross_gram;
    SmallVector selected_prior(0);
    std::vector<int> selected;
    std::vector<char> used(dictionary.bases.cols(), 0);
    // Orthonormal basis of the selected bases (in 3D): a basis in their span
    // adds nothing and makes the solves singular (e.g. the mean columns of a
    // node and of its children are linearly dependent).
    Eigen::Matrix<double, kPoseDim, Eigen::Dynamic, 0, kPoseDim, kPoseDim> span(kPoseDim, 0);
    // Per selected basis b: its observed joints weighted-centred and
    // sqrt-weighted, x_b = CentredJoints(b) as a column (x y z per joint), and
    // its moments with the target t and with the mean's x_m: P_b = sum_l t_l
    // x_bl^T (2 x 3, row-major) and C_b = sym(sum_l x_bl x_ml^T). Then the
    // ridge's right side is c(M b) . (t - M x_m) = <M, P_b> - <M^T M, C_b>,
    // and an inner iteration never touches the 54-vectors.
    const int observed3 = 3 * static_cast<int>(frame.joints.size());
    Eigen::Matrix<double, 3 * kNumJoints, kPoseDim> centred_bases;
    std::vector<std::array<double, 6>> target_moment, mean_moment;
    std::array<const double*, kMaxBlock> centred_columns{};  // centred_bases' columns, one per selected basis
    SmallVector w;
    PoseVector pose = mean;
    TargetVector residual = y;  // c(p) - c(M pose)
    r.termination = Termination::kMaxBases;
    for (int step = 0; step < options.max_bases; ++step) {
      // Pick the next basis (Eq. 5, or the largest projection for Ramakrishna).
      // c(M b_j) . residual = b_j . g with g the residual pulled back through
      // M (the residual is weighted-centred), and |c(M b_j)|^2 = <M^T M, G_j>:
      // no basis is projected.
      const double residual_norm = residual.norm();
      const PoseVector g = PullBack(frame, m, residual);
      const Eigen::Matrix3d q = m.transpose() * m;
      const Eigen::Matrix<double, 6, 1> q6(q(0, 0), q(1, 1), q(2, 2), 2 * q(0, 1), 2 * q(0, 2), 2 * q(1, 2));
      for (const auto& [begin, end] : ranges) {
        dots.segment(begin, end - begin).noalias() = dictionary.bases.middleCols(begin, end - begin).transpose() * g;
        norms2.segment(begin, end - begin).noalias() = gram.middleCols(begin, end - begin).transpose() * q6;
      }
      // Eq. 5: the angle to the residual plus the penalty. Within a class
      // the penalty is one, so its best basis has the largest |cosine|, i.e.
      // the largest dot^2 / norm^2 (Ramakrishna: the largest |dot|, one
      // class), the first such in dictionary order; the angle is taken for
      // each class's best only.
      const double inverse_residual_norm = 1.0 / std::max(residual_norm, 1e-300);
      auto angle = [&](double dot2, double norm2) {
        return std::acos(std::min(1.0, std::sqrt(dot2 / norm2) * inverse_residual_norm));
      };
      // Adaptive locality: the penalty fades as exp(-widen x the relative residual).
      const double penalty_scale =
          options.locality_widen > 0 ? std::exp(-options.locality_widen * residual_norm / frame.target_norm) : 1.0;
      for (ClassBest& c : class_best) c = ClassBest{};
      class_best.resize(class_penalty.size());
      const bool rank_all = step == 0 && first_rank > 0;
      std::vector<std::pair<double, int>> ranked;  // only filled for a forced first pick
      for (size_t gi = 0; gi < groups.size(); ++gi) {
        ClassBest c = class_best[group_class[gi]];  // a copy: kept in registers over the group
        for (int j = dictionary.group_begin[groups[gi]]; j < dictionary.group_begin[groups[gi] + 1]; ++j) {
          if (used[j]) continue;
          const double norm2 = norms2[j];
          if (!(norm2 > 1e-24)) continue;
          const double dot2 = dots[j] * dots[j];
          if (rank_all)  // without locality the order of the angles is that of dot^2 / norm^2
            ranked.emplace_back(ramakrishna ? -dot2
                                : local     ? angle(dot2, norm2) + penalty_scale * class_penalty[group_class[gi]]
                                            : -dot2 / norm2,
                                j);
          if (c.pick < 0 || (ramakrishna ? dot2 > c.dot2 : dot2 * c.norm2 > c.dot2 * norm2)) {
            c.dot2 = dot2;
            c.norm2 = norm2;
            c.pick = j;
          }
        }
        class_best[group_class[gi]] = c;
      }
      int pick = -1;
      double pick_score = kInf;
      for (size_t cls = 0; cls < class_best.size(); ++cls) {
        const ClassBest& c = class_best[cls];
        if (c.pick < 0) continue;
        const double score = ramakrishna ? -c.dot2 : angle(c.dot2, c.norm2) + penalty_scale * class_penalty[cls];
        // Equal scores: the basis first in dictionary order, as group by group.
        if (score < pick_score || (score == pick_score && c.pick < pick)) {
          pick_score = score;
          pick = c.pick;
        }
      }
      if (rank_all) {
        // A multi-start of the anchor-free methods: begin with the first_rank-th best basis.
        if (static_cast<int>(ranked.size()) <= first_rank) {
          r.termination = Termination::kNoMoreBases;
          break;
        }
        std::nth_element(ranked.begin(), ranked.begin() + first_rank, ranked.end());
        pick = ranked[first_rank].second;
      }
      if (pick < 0) {
        r.termination = Termination::kNoMoreBases;
        break;
      }
      used[pick] = 1;
      PoseVector fresh = dictionary.Basis(pick);
      if (span.cols() > 0) fresh -= span * (span.transpose() * fresh);
      if (fresh.norm() < 1e-6) {
        --step;  // dependent: skip it and pick again
        continue;
      }
      span.conservativeResize(Eigen::NoChange, span.cols() + 1);
      span.col(span.cols() - 1) = fresh.normalized();
      selected.push_back(pick);
      const int k = static_cast<int>(selected.size());
      if (!options.limb_constraint)
        for (int t = 0; t < k; ++t) cross_gram.push_back(CrossGram(pick, selected[t]));
      selected_prior.conservativeResize(k);
      selected_prior[k - 1] = PriorOf(&pick, 1)[0];
      {
        const double* b = dictionary.bases.data() + static_cast<Eigen::Index>(kPoseDim) * pick;
        double* xb = centred_bases.col(k - 1).data();
        centred_columns[k - 1] = xb;
        const Eigen::Vector3d& c = centroid[pick];
        std::array<double, 6> pt{};
        Eigen::Matrix3d cm = Eigen::Matrix3d::Zero();
        for (size_t i = 0; i < frame.joints.size(); ++i) {
          for (int d = 0; d < 3; ++d) {
            const double v = frame.sqrt_weight[i] * (b[3 * frame.joints[i] + d] - c[d]);
            xb[3 * i + d] = v;
            pt[d] += frame.target[2 * i] * v;
            pt[3 + d] += frame.target[2 * i + 1] * v;
          }
          cm.noalias() += Eigen::Map<const Eigen::Vector3d>(xb + 3 * i) * frame.centred_mean.col(i).transpose();
        }
        target_moment.push_back(pt);
        mean_moment.push_back({cm(0, 0), cm(1, 1), cm(2, 2), 0.5 * (cm(0, 1) + cm(1, 0)), 0.5 * (cm(0, 2) + cm(2, 0)),
                               0.5 * (cm(1, 2) + cm(2, 1))});
      }
      // Alternate coefficients and camera.
      TargetVector previous = frame.target - residual;
      for (int it = 0; it < options.inner_iterations; ++it) {
        ++r.iterations;
        if (options.limb_constraint) {
          y = frame.target - ProjectColumns(m, frame.centred_mean);
          ProjectedBases a;
          ProjectBases(frame, m, dictionary, selected.data(), k, &a);
          w = SolveCoefficients(a, y, selected);
        } else {
          // The ridge solve of SolveRidge from the moments: A^T A = <M^T M, G>,
          // A^T y = <M, P> - <M^T M, C>.
          const Eigen::Matrix3d q = m.transpose() * m;
          SmallMatrix normal(k, k);
          for (int i = 0, at = 0; i < k; ++i)
            for (int j = 0; j <= i; ++j) normal(i, j) = SymmetricInner(q, cross_gram[at++]);
          SmallVector aty(k);
          for (int t = 0; t < k; ++t) {
            const std::array<double, 6>& pt = target_moment[t];
            aty[t] = m(0, 0) * pt[0] + m(0, 1) * pt[1] + m(0, 2) * pt[2] + m(1, 0) * pt[3] + m(1, 1) * pt[4] +
                     m(1, 2) * pt[5] - SymmetricInner(q, mean_moment[t]);
          }
          normal.diagonal() += selected_prior;
          normal.diagonal().array() += 1e-12 * LargestDiagonal(normal);
          w = aty;
          SmallMatrix factor = normal;
          if (!CholeskySolve(&factor, &w)) {
            normal.triangularView<Eigen::StrictlyUpper>() = normal.transpose();
            w = normal.ldlt().solve(aty);
          }
        }
        // x = CentredJoints(mean + sum_t w_t b_t), from the centred bases.
        Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> x(3, frame.centred_mean.cols());
        Combine(frame.centred_mean.data(), centred_columns.data(), w.data(), k, observed3, x.data());
        if (options.refine_camera && RefitCamera(x, frozen_scale, &camera)) m = camera.Projection();
        const TargetVector projected = ProjectColumns(m, x);
        residual = frame.target - projected;
        const double change = (projected - previous).norm() / frame.target_norm;
        previous = projected;
        if (change < options.inner_tolerance) break;
      }
      if (residual.norm() / frame.target_norm < options.tolerance) {
        r.termination = Termination::kTolerance;
        break;
      }
    }
    // The final pose, and T for it and the final camera.
    std::array<const double*, kMaxBlock> columns{};
    for (size_t t = 0; t < selected.size(); ++t)
      columns[t] = dictionary.bases.data() + static_cast<Eigen::Index>(kPoseDim) * selected[t];
    Combine(mean.data(), columns.data(), w.data(), static_cast<int>(selected.size()), kPoseDim, pose.data());
    const JointPositions joints = ToJointPositions(pose);
    Eigen::Vector2d mean2 = Eigen::Vector2d::Zero(), mean_proj = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < frame.joints.size(); ++i) {
      const double wi = frame.sqrt_weight[i] * frame.sqrt_weight[i];
      mean2 += wi * observation.keypoints_in_image.col(frame.joints[i]);
      mean_proj += wi * (m * joints.col(frame.joints[i]));
    }
    camera.translation = (mean2 - mean_proj) / frame.total_weight;
    r.success = true;
    r.joints_in_model = joints;
    r.camera = camera;
    r.selected_bases = selected;
    for (int j : selected) r.selected_nodes.push_back(dictionary.group_of_basis[j]);
    r.coefficients = w;
    r.relative_error = residual.norm() / frame.target_norm;
    run.objective = residual.squaredNorm() + (PriorOf(selected).array() * w.array().square()).sum();
    r.reprojection_rmse = residual.norm() / std::sqrt(frame.total_weight);
    return run;
  }
};

}  // namespace plcr::pmp
