// Solver::Solve (pmp_solver.h): one PMP run as its phases, the candidate
// groups, the pick of the next basis, its moments, the alternation of
// coefficients and camera, and the final pose.
#include "internal/pmp_solver.h"

namespace plcr::pmp {
namespace {

// The state of one PMP run (Solver::Solve) and its phases.
struct PmpRun {
  const Solver& solver;
  const ReconstructOptions& options;
  const ReconstructionModel& model;
  const Observation& observation;
  const Frame& frame;
  const Dictionary& dictionary;
  const int first_rank;
  Solver::Run run;
  WeakPerspectiveCamera camera;
  const double frozen_scale;
  const PoseModel& pm;
  const PoseVector& mean;
  const bool ramakrishna;
  Eigen::Matrix<double, 2, 3> m;
  TargetVector y;

  // Candidate groups (nodes) with their locality penalty (Eq. 5), and
  // their columns as contiguous ranges of the dictionary.
  bool local = false;
  // The penalty depends on the tree distance only: groups at one distance
  // share a class (the anchor-free runs have one class, penalty 0).
  std::vector<int> groups, group_class;
  std::vector<double> class_penalty;
  std::vector<std::pair<int, int>> ranges;
  Eigen::VectorXd dots, norms2;
  struct ClassBest {
    int pick = -1;  // the class's best basis so far
    double dot2 = 0, norm2 = 1;
  };
  std::vector<ClassBest> class_best;
  // The cross Grams of the selected bases (lower triangle, row-major
  // packed: entry (i, j <= i) at i (i + 1) / 2 + j) and their prior.
  std::vector<std::array<double, 6>> cross_gram;
  SmallVector selected_prior = SmallVector(0);
  std::vector<int> selected;
  std::vector<char> used;
  // Orthonormal basis of the selected bases (in 3D): a basis in their span
  // adds nothing and makes the solves singular (e.g. the mean columns of a
  // node and of its children are linearly dependent).
  Eigen::Matrix<double, kPoseDim, Eigen::Dynamic, 0, kPoseDim, kPoseDim> span =
      Eigen::Matrix<double, kPoseDim, Eigen::Dynamic, 0, kPoseDim, kPoseDim>(kPoseDim, 0);
  // Per selected basis b: its observed joints weighted-centred and
  // sqrt-weighted, x_b = CentredJoints(b) as a column (x y z per joint), and
  // its moments with the target t and with the mean's x_m: P_b = sum_l t_l
  // x_bl^T (2 x 3, row-major) and C_b = sym(sum_l x_bl x_ml^T). Then the
  // ridge's right side is c(M b) . (t - M x_m) = <M, P_b> - <M^T M, C_b>,
  // and an inner iteration never touches the 54-vectors.
  const int observed3;
  Eigen::Matrix<double, 3 * kNumJoints, kPoseDim> centred_bases;
  std::vector<std::array<double, 6>> target_moment, mean_moment;
  std::array<const double*, kMaxBlock> centred_columns{};  // centred_bases' columns, one per selected basis
  SmallVector w;
  PoseVector pose;
  TargetVector residual;  // c(p) - c(M pose)
  // With basis_penalty: the state after each added basis, and the penalty of the count kept.
  struct Step {
    int count = 0;
    SmallVector w;
    WeakPerspectiveCamera camera;
    TargetVector residual;
    double objective = 0;
  };
  std::vector<Step> steps;
  double count_penalty = 0;

  PmpRun(const Solver& s, const WeakPerspectiveCamera& initial, int rank)
      : solver(s),
        options(s.options),
        model(s.model),
        observation(s.observation),
        frame(s.frame),
        dictionary(s.dictionary),
        first_rank(rank),
        camera(initial),
        frozen_scale(initial.scale),
        pm(s.model.model()),
        mean(pm.global_mean),
        ramakrishna(s.options.method == ReconstructMethod::kRamakrishna),
        observed3(3 * static_cast<int>(s.frame.joints.size())) {
    m = camera.Projection();
    y = frame.target - ProjectCentred(frame, m, mean);
  }

  // The groups a run may pick from: all, or (plcr, around an anchor) those
  // within locality_max_distance of it, with their penalty classes.
  void SelectCandidateGroups(int anchor, const std::vector<int>& path) {
    ReconstructResult& r = run.result;
    local = options.method == ReconstructMethod::kPlcr && anchor >= 0;
    if (local) {
      r.anchor_node = anchor;
      r.anchor_path = path;
      r.anchor_depth = pm.nodes[r.anchor_node].depth;
    }
    class_penalty.assign(local ? options.locality_max_distance + 1 : 1, 0.0);
    if (local)
      for (int dist = 0; dist <= options.locality_max_distance; ++dist)
        class_penalty[dist] = options.locality_weight * std::exp(dist / options.locality_sigma);
    for (int g = 0; g < dictionary.NumGroups(); ++g) {
      int cls = 0;
      if (local) {
        cls = model.NodeDistance(g, r.anchor_node);
        if (cls > options.locality_max_distance) continue;
      }
      groups.push_back(g);
      group_class.push_back(cls);
      solver.EnsureGram(g);
      const int begin = dictionary.group_begin[g], end = dictionary.group_begin[g + 1];
      if (!ranges.empty() && ranges.back().second == begin)
        ranges.back().second = end;
      else
        ranges.emplace_back(begin, end);
    }
    dots.resize(dictionary.bases.cols());
    norms2.resize(dictionary.bases.cols());
    used.assign(dictionary.bases.cols(), 0);
    pose = mean;
    residual = y;
  }

  // c(M b_j) . residual = b_j . g with g the residual pulled back through
  // M (the residual is weighted-centred), and |c(M b_j)|^2 = <M^T M, G_j>:
  // no basis is projected.
  void ProjectResidualOnCandidates() {
    const PoseVector g = PullBack(frame, m, residual);
    const Eigen::Matrix3d q = m.transpose() * m;
    const Eigen::Matrix<double, 6, 1> q6(q(0, 0), q(1, 1), q(2, 2), 2 * q(0, 1), 2 * q(0, 2), 2 * q(1, 2));
    for (const auto& [begin, end] : ranges) {
      dots.segment(begin, end - begin).noalias() = dictionary.bases.middleCols(begin, end - begin).transpose() * g;
      norms2.segment(begin, end - begin).noalias() = solver.gram.middleCols(begin, end - begin).transpose() * q6;
    }
  }

  static double Angle(double dot2, double norm2, double inverse_residual_norm) {
    return std::acos(std::min(1.0, std::sqrt(dot2 / norm2) * inverse_residual_norm));
  }

  // Each class's best unused basis into class_best; with rank_all, every
  // candidate's score into *ranked too.
  void FindClassBests(bool rank_all, double inverse_residual_norm, double penalty_scale,
                      std::vector<std::pair<double, int>>* ranked) {
    for (ClassBest& c : class_best) c = ClassBest{};
    class_best.resize(class_penalty.size());
    for (size_t gi = 0; gi < groups.size(); ++gi) {
      ClassBest c = class_best[group_class[gi]];  // a copy: kept in registers over the group
      for (int j = dictionary.group_begin[groups[gi]]; j < dictionary.group_begin[groups[gi] + 1]; ++j) {
        if (used[j]) continue;
        const double norm2 = norms2[j];
        if (!(norm2 > 1e-24)) continue;
        const double dot2 = dots[j] * dots[j];
        if (rank_all)  // without locality the order of the angles is that of dot^2 / norm^2
          ranked->emplace_back(
              ramakrishna ? -dot2
              : local     ? Angle(dot2, norm2, inverse_residual_norm) + penalty_scale * class_penalty[group_class[gi]]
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
  }

  // The best of the classes' best (-1: none).
  int BestOfClasses(double inverse_residual_norm, double penalty_scale) const {
    int pick = -1;
    double pick_score = kInf;
    for (size_t cls = 0; cls < class_best.size(); ++cls) {
      const ClassBest& c = class_best[cls];
      if (c.pick < 0) continue;
      const double score =
          ramakrishna ? -c.dot2 : Angle(c.dot2, c.norm2, inverse_residual_norm) + penalty_scale * class_penalty[cls];
      // Equal scores: the basis first in dictionary order, as group by group.
      if (score < pick_score || (score == pick_score && c.pick < pick)) {
        pick_score = score;
        pick = c.pick;
      }
    }
    return pick;
  }

  // The next basis (Eq. 5, or the largest projection for Ramakrishna); -1
  // when there is none. Eq. 5: the angle to the residual plus the penalty.
  // Within a class the penalty is one, so its best basis has the largest
  // |cosine|, i.e. the largest dot^2 / norm^2 (Ramakrishna: the largest
  // |dot|, one class), the first such in dictionary order; the angle is
  // taken for each class's best only.
  int PickBasis(int step) {
    const double residual_norm = residual.norm();
    ProjectResidualOnCandidates();
    const double inverse_residual_norm = 1.0 / std::max(residual_norm, 1e-300);
    // Adaptive locality: the penalty fades as exp(-widen x the relative residual).
    const double penalty_scale =
        options.locality_widen > 0 ? std::exp(-options.locality_widen * residual_norm / frame.target_norm) : 1.0;
    const bool rank_all = step == 0 && first_rank > 0;
    std::vector<std::pair<double, int>> ranked;  // only filled for a forced first pick
    FindClassBests(rank_all, inverse_residual_norm, penalty_scale, &ranked);
    int pick = BestOfClasses(inverse_residual_norm, penalty_scale);
    if (rank_all) {
      // A multi-start of the anchor-free methods: begin with the first_rank-th best basis.
      if (static_cast<int>(ranked.size()) <= first_rank) return -1;
      std::nth_element(ranked.begin(), ranked.begin() + first_rank, ranked.end());
      pick = ranked[first_rank].second;
    }
    return pick;
  }

  // The picked basis into the selection with its cross Grams, prior and
  // moments; false (nothing added) when it is in the span of the selected ones.
  bool AddBasis(int pick) {
    PoseVector fresh = dictionary.Basis(pick);
    if (span.cols() > 0) fresh -= span * (span.transpose() * fresh);
    if (fresh.norm() < 1e-6) return false;
    span.conservativeResize(Eigen::NoChange, span.cols() + 1);
    span.col(span.cols() - 1) = fresh.normalized();
    selected.push_back(pick);
    const int k = static_cast<int>(selected.size());
    if (!options.limb_constraint)
      for (int t = 0; t < k; ++t) cross_gram.push_back(solver.CrossGram(pick, selected[t]));
    selected_prior.conservativeResize(k);
    selected_prior[k - 1] = solver.PriorOf(&pick, 1)[0];
    AddCentredBasis(pick, k);
    return true;
  }

  // x_b, P_b and C_b of the k-th selected basis (see centred_bases).
  void AddCentredBasis(int pick, int k) {
    const double* b = dictionary.bases.data() + static_cast<Eigen::Index>(kPoseDim) * pick;
    double* xb = centred_bases.col(k - 1).data();
    centred_columns[k - 1] = xb;
    const Eigen::Vector3d& c = solver.centroid[pick];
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

  // The ridge solve of SolveRidge from the moments: A^T A = <M^T M, G>,
  // A^T y = <M, P> - <M^T M, C>.
  SmallVector RidgeFromMoments(int k) const {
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
    SmallVector solution = aty;
    SmallMatrix factor = normal;
    if (!CholeskySolve(&factor, &solution)) {
      normal.triangularView<Eigen::StrictlyUpper>() = normal.transpose();
      solution = normal.ldlt().solve(aty);
    }
    return solution;
  }

  // Alternate coefficients and camera over the k selected bases.
  void AlternateCoefficientsAndCamera() {
    const int k = static_cast<int>(selected.size());
    TargetVector previous = frame.target - residual;
    for (int it = 0; it < options.inner_iterations; ++it) {
      ++run.result.iterations;
      if (options.limb_constraint) {
        y = frame.target - ProjectColumns(m, frame.centred_mean);
        ProjectedBases a;
        ProjectBases(frame, m, dictionary, selected.data(), k, &a);
        w = solver.SolveCoefficients(a, y, selected);
      } else {
        w = RidgeFromMoments(k);
      }
      // x = CentredJoints(mean + sum_t w_t b_t), from the centred bases.
      Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> x(3, frame.centred_mean.cols());
      Combine(frame.centred_mean.data(), centred_columns.data(), w.data(), k, observed3, x.data());
      if (options.refine_camera && solver.RefitCamera(x, frozen_scale, &camera)) m = camera.Projection();
      const TargetVector projected = ProjectColumns(m, x);
      residual = frame.target - projected;
      const double change = (projected - previous).norm() / frame.target_norm;
      previous = projected;
      if (change < options.inner_tolerance) break;
    }
  }

  // The final pose, and T for it and the final camera.
  void Finish() {
    ReconstructResult& r = run.result;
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
    run.objective = Objective() + count_penalty;
    r.reprojection_rmse = residual.norm() / std::sqrt(frame.total_weight);
  }

  double Objective() const {
    return residual.squaredNorm() + (solver.PriorOf(selected).array() * w.array().square()).sum();
  }

  // basis_penalty: back to the step whose objective + penalty k s^2 is lowest.
  void KeepBestCount() {
    if (steps.size() < 2) return;
    const Step& all = steps.back();
    // Degrees of freedom left: the centred 2D coordinates less the coefficients and the camera's rotation and scale.
    const double dof = std::max(1.0, static_cast<double>(residual.size()) - all.count - 4.0);
    const double s2 = all.objective / dof;
    size_t best = steps.size() - 1;
    double best_score = kInf;
    for (size_t k = 0; k < steps.size(); ++k) {
      const double score = steps[k].objective + options.basis_penalty * steps[k].count * s2;
      if (score < best_score) best_score = score, best = k;
    }
    const Step& keep = steps[best];
    selected.resize(static_cast<size_t>(keep.count));
    w = keep.w;
    camera = keep.camera;
    m = camera.Projection();
    residual = keep.residual;
    count_penalty = options.basis_penalty * keep.count * s2;
  }

  // Bases one at a time, each followed by the alternation, until max_bases,
  // no basis is left, or the residual is below tolerance.
  void SelectBases() {
    ReconstructResult& r = run.result;
    r.termination = Termination::kMaxBases;
    for (int step = 0; step < options.max_bases; ++step) {
      const int pick = PickBasis(step);
      if (pick < 0) {
        r.termination = Termination::kNoMoreBases;
        break;
      }
      used[pick] = 1;
      if (!AddBasis(pick)) {
        --step;  // dependent: skip it and pick again
        continue;
      }
      AlternateCoefficientsAndCamera();
      if (options.basis_penalty > 0)
        steps.push_back({static_cast<int>(selected.size()), w, camera, residual, Objective()});
      if (residual.norm() / frame.target_norm < options.tolerance) {
        r.termination = Termination::kTolerance;
        break;
      }
    }
    if (options.basis_penalty > 0) KeepBestCount();
  }
};

}  // namespace

Solver::Run Solver::Solve(const WeakPerspectiveCamera& initial, int anchor, const std::vector<int>& path,
                          int first_rank) const {
  PmpRun pmp(*this, initial, first_rank);
  pmp.SelectCandidateGroups(anchor, path);
  pmp.SelectBases();
  pmp.Finish();
  return std::move(pmp.run);
}

}  // namespace plcr::pmp
