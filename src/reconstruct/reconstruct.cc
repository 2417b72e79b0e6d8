#include "reconstruct/reconstruct.h"

#include "reconstruct/constrained_lsq.h"
#include "util/error.h"
#include "util/parallel.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <tuple>

namespace plcr {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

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

// The small matrices of one call live on the stack: at most 2 x 18 rows, a
// node block of at most 55 columns (its mean column and at most 54
// components), and at most 54 selected bases (a basis in the span of the
// selected ones is skipped, so there are never more than the pose dimension).
constexpr int kMaxRows = 2 * kNumJoints;
constexpr int kMaxBlock = kPoseDim + 1;
using TargetVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
using ProjectedBases = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxBlock>;
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxBlock, kMaxBlock>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxBlock, 1>;

// The fixed data of one call: observed joints, weights, the centred target.
struct Frame {
  std::vector<int> joints;  // observed joints
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kNumJoints, 1> sqrt_weight;  // per observed joint
  double total_weight = 0;
  TargetVector target;  // c(p): sqrt-weighted, weighted-centred 2D points (2L)
  double target_norm = 0;
  // The mean pose's observed joints, weighted-centred and sqrt-weighted: c(M mean) = M centred_mean.
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> centred_mean;
};

// The observed joints of a pose, weighted-centred and sqrt-weighted (3 x L):
// c(M pose) = M CentredJoints(pose), column by column.
Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> CentredJoints(const Frame& f, const PoseVector& pose) {
  const int n = static_cast<int>(f.joints.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) mean += f.sqrt_weight[i] * f.sqrt_weight[i] * pose.segment<3>(3 * f.joints[i]);
  mean /= f.total_weight;
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> x(3, n);
  for (int i = 0; i < n; ++i) x.col(i) = f.sqrt_weight[i] * (pose.segment<3>(3 * f.joints[i]) - mean);
  return x;
}

// M x, column by column, as a 2L vector (x from CentredJoints).
TargetVector ProjectColumns(const Eigen::Matrix<double, 2, 3>& m,
                            const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints>& x) {
  TargetVector out(2 * x.cols());
  Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kNumJoints>>(out.data(), 2, x.cols()).noalias() = m.lazyProduct(x);
  return out;
}

// c(M x): the projection of a 54-vector, weighted-centred and sqrt-weighted,
// over the observed joints. This is what the residual is made of once T is
// solved for (T = weighted mean), so T never appears explicitly.
void ProjectCentred(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const double* pose, double* out) {
  const int n = static_cast<int>(f.joints.size());
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, kNumJoints> q;
  for (int i = 0; i < n; ++i) {
    const int l = f.joints[i];
    q.col(i) = m * Eigen::Map<const Eigen::Vector3d>(pose + 3 * l);
    mean += f.sqrt_weight[i] * f.sqrt_weight[i] * q.col(i);
  }
  mean /= f.total_weight;
  for (int i = 0; i < n; ++i) {
    out[2 * i] = f.sqrt_weight[i] * (q(0, i) - mean[0]);
    out[2 * i + 1] = f.sqrt_weight[i] * (q(1, i) - mean[1]);
  }
}

TargetVector ProjectCentred(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const PoseVector& pose) {
  TargetVector out(2 * f.joints.size());
  ProjectCentred(f, m, pose.data(), out.data());
  return out;
}

// The 54-vector g with c(M x) . r = x . g for every pose x, for a residual
// r that is weighted-centred and sqrt-weighted like c(.) (its joints' sqrt-weighted sum is 0).
PoseVector PullBack(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const TargetVector& r) {
  PoseVector g = PoseVector::Zero();
  for (size_t i = 0; i < f.joints.size(); ++i) {
    const double rx = f.sqrt_weight[i] * r[2 * i], ry = f.sqrt_weight[i] * r[2 * i + 1];
    g.segment<3>(3 * f.joints[i]) = m.row(0).transpose() * rx + m.row(1).transpose() * ry;
  }
  return g;
}

// <Q, G> for a symmetric 3 x 3 Q and a symmetric G stored as xx yy zz xy xz yz.
double SymmetricInner(const Eigen::Matrix3d& q, const std::array<double, 6>& g) {
  return q(0, 0) * g[0] + q(1, 1) * g[1] + q(2, 2) * g[2] + 2 * (q(0, 1) * g[3] + q(0, 2) * g[4] + q(1, 2) * g[5]);
}

// c(M b_j) for the bases listed (2L x count, count <= kMaxBlock): each
// basis's joints projected, weighted-centred and sqrt-weighted, as ProjectCentred.
void ProjectBases(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const Dictionary& d, const int* indices,
                  int count, ProjectedBases* out) {
  const int n = static_cast<int>(f.joints.size());
  out->resize(2 * n, count);
  const double m00 = m(0, 0), m01 = m(0, 1), m02 = m(0, 2), m10 = m(1, 0), m11 = m(1, 1), m12 = m(1, 2);
  for (int k = 0; k < count; ++k) {
    const double* b = d.bases.data() + static_cast<Eigen::Index>(kPoseDim) * indices[k];
    double* o = out->data() + static_cast<Eigen::Index>(2 * n) * k;
    double mx = 0, my = 0;
    for (int i = 0; i < n; ++i) {
      const double* p = b + 3 * f.joints[i];
      const double x = m00 * p[0] + m01 * p[1] + m02 * p[2];
      const double y = m10 * p[0] + m11 * p[1] + m12 * p[2];
      o[2 * i] = x;
      o[2 * i + 1] = y;
      const double w = f.sqrt_weight[i] * f.sqrt_weight[i];
      mx += w * x;
      my += w * y;
    }
    mx /= f.total_weight;
    my /= f.total_weight;
    for (int i = 0; i < n; ++i) {
      o[2 * i] = f.sqrt_weight[i] * (o[2 * i] - mx);
      o[2 * i + 1] = f.sqrt_weight[i] * (o[2 * i + 1] - my);
    }
  }
}

// out = base + sum_k w_k columns_k over `length` entries, each entry summed
// in the order of the columns, six entries at a time kept in registers (the
// compiler packs them; an axpy per column would store and reload out once
// per column).
void Combine(const double* base, const double* const* columns, const double* w, int count, int length,
             double* __restrict out) {
  int e = 0;
  for (; e + 6 <= length; e += 6) {
    double v0 = base[e], v1 = base[e + 1], v2 = base[e + 2], v3 = base[e + 3], v4 = base[e + 4], v5 = base[e + 5];
    for (int k = 0; k < count; ++k) {
      const double* c = columns[k] + e;
      const double a = w[k];
      v0 += a * c[0];
      v1 += a * c[1];
      v2 += a * c[2];
      v3 += a * c[3];
      v4 += a * c[4];
      v5 += a * c[5];
    }
    out[e] = v0;
    out[e + 1] = v1;
    out[e + 2] = v2;
    out[e + 3] = v3;
    out[e + 4] = v4;
    out[e + 5] = v5;
  }
  for (; e < length; ++e) {
    double v = base[e];
    for (int k = 0; k < count; ++k) v += w[k] * columns[k][e];
    out[e] = v;
  }
}

// Solves S x = b in place (b becomes x) for a symmetric positive definite S
// by Cholesky: only S's lower triangle is read, and its strict upper triangle
// is overwritten (by the factor's transpose). False when a pivot is not
// positive; then x is not usable.
bool CholeskySolve(SmallMatrix* s, SmallVector* b) {
  SmallMatrix& l = *s;
  SmallVector& x = *b;
  const Eigen::Index k = l.rows();
  // The factor's rows are read along (l(i, p) for p < j), so it is built in
  // the upper triangle of u = l^T, whose columns are contiguous; the pivots'
  // reciprocals replace the divisions.
  double* u = l.data();  // u[p + i * k] = l(i, p) for p <= i
  std::array<double, kMaxBlock> inverse_pivot;
  for (Eigen::Index j = 0; j < k; ++j) {
    const double* uj = u + j * k;
    double d = l(j, j);
    for (Eigen::Index p = 0; p < j; ++p) d -= uj[p] * uj[p];
    if (!(d > 0)) return false;
    d = std::sqrt(d);
    const double inverse = 1.0 / d;
    inverse_pivot[j] = inverse;
    for (Eigen::Index i = j + 1; i < k; ++i) {
      double* ui = u + i * k;
      double v = l(i, j);  // the lower triangle (row i > j, column j) is still S's
      for (Eigen::Index p = 0; p < j; ++p) v -= ui[p] * uj[p];
      ui[j] = v * inverse;
    }
  }
  for (Eigen::Index i = 0; i < k; ++i) {
    const double* ui = u + i * k;
    double v = x[i];
    for (Eigen::Index p = 0; p < i; ++p) v -= ui[p] * x[p];
    x[i] = v * inverse_pivot[i];
  }
  for (Eigen::Index i = k - 1; i >= 0; --i) {
    double v = x[i];
    for (Eigen::Index p = i + 1; p < k; ++p) v -= u[i + p * k] * x[p];
    x[i] = v * inverse_pivot[i];
  }
  return true;
}

// max(1, the largest diagonal entry): the scale of the tiny ridge that keeps
// a rank-deficient system solvable.
double LargestDiagonal(const SmallMatrix& m) {
  double largest = 1.0;
  for (Eigen::Index i = 0; i < m.rows(); ++i) largest = std::max(largest, m(i, i));
  return largest;
}

// Ridge solve: min |A w - y|^2 + sum_j prior_j w_j^2; `gram` gets A^T A.
SmallVector SolveRidge(const ProjectedBases& a, const TargetVector& y, const SmallVector& prior,
                       double* objective = nullptr, SmallMatrix* gram = nullptr) {
  const Eigen::Index k = a.cols();
  SmallMatrix normal(k, k);
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = 0; j <= i; ++j) normal(i, j) = normal(j, i) = a.col(i).dot(a.col(j));
  if (gram) *gram = normal;
  normal.diagonal() += prior;
  // A tiny ridge keeps a rank-deficient system solvable (a basis that projects to ~0).
  normal.diagonal().array() += 1e-12 * LargestDiagonal(normal);
  const SmallVector aty = a.transpose() * y;
  SmallVector w = aty;
  SmallMatrix factor = normal;
  if (!CholeskySolve(&factor, &w)) w = normal.ldlt().solve(aty);
  if (objective) *objective = (a * w - y).squaredNorm() + (prior.array() * w.array().square()).sum();
  return w;
}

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
    r.termination = "max_bases";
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
          r.termination = "no_more_bases";
          break;
        }
        std::nth_element(ranked.begin(), ranked.begin() + first_rank, ranked.end());
        pick = ranked[first_rank].second;
      }
      if (pick < 0) {
        r.termination = "no_more_bases";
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
        r.termination = "tolerance";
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

void Fail(ReconstructResult* result, const std::string& why) {
  *result = ReconstructResult{};
  result->success = false;
  result->termination = why;
  result->joints_in_model.setConstant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace

bool ReconstructOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (max_bases < 1) return fail(fmt::format("max_bases (E) must be >= 1, got {}", max_bases));
  if (!(locality_weight >= 0)) return fail(fmt::format("locality_weight (lambda) must be >= 0, got {}", locality_weight));
  if (!(locality_sigma > 0)) return fail(fmt::format("locality_sigma must be > 0, got {}", locality_sigma));
  if (!(locality_widen >= 0) || !std::isfinite(locality_widen))
    return fail(fmt::format("locality_widen must be finite and >= 0, got {}", locality_widen));
  if (locality_max_distance < 0) return fail(fmt::format("locality_max_distance (d_M) must be >= 0, got {}", locality_max_distance));
  if (!(tolerance >= 0)) return fail(fmt::format("tolerance (tau) must be >= 0, got {}", tolerance));
  if (inner_iterations < 1) return fail(fmt::format("inner_iterations must be >= 1, got {}", inner_iterations));
  if (!(inner_tolerance >= 0)) return fail("inner_tolerance must be >= 0");
  if (!(prior_weight >= 0)) return fail(fmt::format("prior_weight must be >= 0, got {}", prior_weight));
  if (anchor_score == AnchorScore::kMarginalLikelihood && !(prior_weight > 0))
    return fail("the marginal-likelihood anchor score needs prior_weight > 0");
  if (sparse_starts < 1) return fail(fmt::format("sparse_starts must be >= 1, got {}", sparse_starts));
  if (anchor_refine < 0) return fail(fmt::format("anchor_refine must be >= 0, got {}", anchor_refine));
  if (anchor_refine_nodes < 1) return fail(fmt::format("anchor_refine_nodes must be >= 1, got {}", anchor_refine_nodes));
  if (free_starts < 0) return fail(fmt::format("free_starts must be >= 0, got {}", free_starts));
  if (!(bone_weight >= 0)) return fail(fmt::format("bone_weight must be >= 0, got {}", bone_weight));
  if (!(density_weight >= 0)) return fail(fmt::format("density_weight must be >= 0, got {}", density_weight));
  if (max_hypotheses < 0) return fail(fmt::format("max_hypotheses must be >= 0, got {}", max_hypotheses));
  if (body_passes < 0 || body_passes > 5) return fail(fmt::format("body_passes must be in [0, 5], got {}", body_passes));
  if (!body.Check(error)) return false;
  if (anchor_candidates < 1) return fail(fmt::format("anchor_candidates must be >= 1, got {}", anchor_candidates));
  if (warm_anchor_candidates < 0)
    return fail(fmt::format("warm_anchor_candidates must be >= 0 (0 = as anchor_candidates), got {}", warm_anchor_candidates));
  if (warm_free_starts < -1)
    return fail(fmt::format("warm_free_starts must be >= -1 (-1 = as free_starts), got {}", warm_free_starts));
  if (std::isnan(warm_fallback)) return fail("warm_fallback must be a number or infinity");
  if (warm_other_anchors < 0 || warm_other_free < 0)
    return fail(fmt::format("warm_other_anchors and warm_other_free must be >= 0, got {} and {}", warm_other_anchors,
                            warm_other_free));
  if (min_observed_joints < 3 || min_observed_joints > kNumJoints)
    return fail(fmt::format("min_observed_joints must be in [3, {}], got {}", kNumJoints, min_observed_joints));
  return true;
}

std::vector<std::string> KnownMethodNames() {
  return {"plcr",        "plcr_lambda_<v>", "sparse",     "ramakrishna", "ramakrishna_2cam", "sparse_prior",
          "sparse_multi", "plcr_prior",      "plcr_multi", "sparse_hybrid", "plcr_hybrid", "default"};
}

std::string DefaultMethodName() { return "plcr_hybrid"; }

namespace {

// "key=value" overrides after the preset name: "plcr_prior:E=12:sigma=2".
// One "key=value" of a method spec; false with *error saying why.
bool ApplyOverride(const std::string& item, ReconstructOptions* o, std::string* error) {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  const size_t eq = item.find('=');
  if (eq == std::string::npos) return fail(fmt::format("'{}' is not key=value", item));
  const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
  char* end = nullptr;
  const double number = std::strtod(value.c_str(), &end);
  const bool numeric = !value.empty() && *end == '\0' && std::isfinite(number);
  // Integer keys take whole numbers only (E=2.7 is refused, not cut to 2).
  auto integer = [&](int* field) {
    if (!numeric || number != std::floor(number) || std::abs(number) > 1e6)
      return fail(fmt::format("{}={}: expected a whole number", key, value));
    *field = static_cast<int>(number);
    return true;
  };
  auto real = [&](double* field) {
    if (!numeric) return fail(fmt::format("{}={}: expected a number", key, value));
    *field = number;
    return true;
  };
  auto flag = [&](bool* field) {
    if (!numeric || (number != 0 && number != 1)) return fail(fmt::format("{}={}: expected 0 or 1", key, value));
    *field = number != 0;
    return true;
  };
  auto choice = [&](const char* a, const char* b) -> int {
    if (value == a) return 0;
    if (value == b) return 1;
    fail(fmt::format("{}={}: expected {} or {}", key, value, a, b));
    return -1;
  };
  if (key == "E") return integer(&o->max_bases);
  if (key == "lambda") return real(&o->locality_weight);
  if (key == "sigma") return real(&o->locality_sigma);
  if (key == "widen") return real(&o->locality_widen);
  if (key == "dM") return integer(&o->locality_max_distance);
  if (key == "tau") return real(&o->tolerance);
  if (key == "inner") return integer(&o->inner_iterations);
  if (key == "inner_tol") return real(&o->inner_tolerance);
  if (key == "beta") return real(&o->prior_weight);
  if (key == "cams") {
    int cams = 0;
    if (!integer(&cams)) return false;
    if (cams != 1 && cams != 2) return fail(fmt::format("cams={}: expected 1 or 2", value));
    o->two_candidate_camera = cams == 2;
    return true;
  }
  if (key == "freeze_scale") return flag(&o->freeze_scale);
  if (key == "limb") return flag(&o->limb_constraint);
  if (key == "min_joints") return integer(&o->min_observed_joints);
  if (key == "anchors") return integer(&o->anchor_candidates);
  if (key == "starts") return integer(&o->sparse_starts);
  if (key == "free") return integer(&o->free_starts);
  if (key == "joint") return flag(&o->joint_anchors);
  if (key == "refine") return integer(&o->anchor_refine);
  if (key == "refine_nodes") return integer(&o->anchor_refine_nodes);
  if (key == "bone_w") return real(&o->bone_weight);
  if (key == "density_w") return real(&o->density_weight);
  if (key == "hypotheses") return integer(&o->max_hypotheses);
  if (key == "body") return integer(&o->body_passes);
  if (key == "body_prior") return real(&o->body.prior);
  if (key == "warm_anchors") return integer(&o->warm_anchor_candidates);
  if (key == "warm_free") return integer(&o->warm_free_starts);
  if (key == "warm_other_anchors") return integer(&o->warm_other_anchors);
  if (key == "warm_other_free") return integer(&o->warm_other_free);
  if (key == "warm_both") return flag(&o->warm_both_torso_cameras);
  if (key == "warm_fallback") {
    if (value == "inf") {
      o->warm_fallback = std::numeric_limits<double>::infinity();
      return true;
    }
    return real(&o->warm_fallback);
  }
  if (key == "select") {
    const int c = choice("objective", "plausible");
    if (c < 0) return false;
    o->run_selection = c == 1 ? RunSelection::kPlausible : RunSelection::kObjective;
    return true;
  }
  if (key == "anchor") {
    const int c = choice("topdown", "all");
    if (c < 0) return false;
    o->anchor_search = c == 1 ? AnchorSearch::kAllNodes : AnchorSearch::kTopDown;
    return true;
  }
  if (key == "score") {
    const int c = choice("reprojection", "ml");
    if (c < 0) return false;
    o->anchor_score = c == 1 ? AnchorScore::kMarginalLikelihood : AnchorScore::kReprojection;
    return true;
  }
  return fail(fmt::format("unknown key '{}' (keys: E, lambda, sigma, dM, widen, tau, inner, inner_tol, beta, cams, "
                          "freeze_scale, limb, min_joints, anchors, starts, free, refine, refine_nodes, joint, anchor, "
                          "score, select, bone_w, density_w, hypotheses, body, body_prior, warm_anchors, warm_free, "
                          "warm_fallback, warm_other_anchors, warm_other_free, warm_both)",
                          key));
}

bool PresetOptions(const std::string& name, ReconstructOptions* o);

}  // namespace

bool ReconstructOptionsForMethod(const std::string& spec, ReconstructOptions* o, std::string* error) {
  const size_t colon = spec.find(':');
  const std::string name = spec.substr(0, colon);
  if (!PresetOptions(name, o)) {
    if (error) {
      std::string known;
      for (const std::string& m : KnownMethodNames()) known += (known.empty() ? "" : ", ") + m;
      *error = fmt::format("unknown method '{}' (methods: {})", name, known);
    }
    return false;
  }
  size_t at = colon;
  while (at != std::string::npos) {
    const size_t next = spec.find(':', at + 1);
    std::string why;
    if (!ApplyOverride(spec.substr(at + 1, next == std::string::npos ? std::string::npos : next - at - 1), o, &why)) {
      if (error) *error = fmt::format("'{}': {}", spec, why);
      return false;
    }
    at = next;
  }
  std::string why;
  if (!o->Check(&why)) {
    if (error) *error = fmt::format("'{}': {}", spec, why);
    return false;
  }
  return true;
}

namespace {

bool PresetOptions(const std::string& name, ReconstructOptions* o) {
  *o = ReconstructOptions{};
  if (name == "default") return ReconstructOptionsForMethod(DefaultMethodName(), o);
  if (name == "plcr") return true;  // the paper as plcr-spec.md reads it
  if (name.rfind("plcr_lambda_", 0) == 0) {
    const std::string value = name.substr(12);
    char* end = nullptr;
    const double lambda = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !(lambda >= 0)) return false;
    o->locality_weight = lambda;
    return true;
  }
  if (name == "sparse") {
    o->method = ReconstructMethod::kSparse;
    o->locality_weight = 0;
    return true;
  }
  if (name == "ramakrishna" || name == "ramakrishna_2cam") {
    o->method = ReconstructMethod::kRamakrishna;
    o->max_bases = 15;
    o->limb_constraint = true;
    o->freeze_scale = false;
    // Inner stop of the paper: 2D change <= ~1 px^2 (relative to a 300 px figure) or 30 iterations.
    o->inner_iterations = 30;
    o->inner_tolerance = 2e-3;
    o->two_candidate_camera = name == "ramakrishna_2cam";
    return true;
  }
  // The second round of plcr-spec.md: coefficient prior, two-candidate camera.
  if (name == "sparse_prior") {
    o->method = ReconstructMethod::kSparse;
    o->locality_weight = 0;
    o->prior_weight = 30;
    o->two_candidate_camera = true;
    o->freeze_scale = false;
    return true;
  }
  if (name == "sparse_multi") {  // plcr_multi without locality: the same prior and as many PMP runs
    PresetOptions("sparse_prior", o);
    o->prior_weight = 20;
    o->sparse_starts = 8;
    return true;
  }
  // plcr_multi's anchored runs and as many anchor-free ones, the result
  // picked by plausibility (docs/method.md "Reconstruction methods").
  if (name == "plcr_hybrid") {
    PresetOptions("plcr_multi", o);
    o->free_starts = 8;
    o->run_selection = RunSelection::kPlausible;
    // Its warm search (docs/results.md "Warm start and smoothing, measured"):
    // the previous camera with 3 + 3 runs and each torso camera with 2 + 2,
    // the cold search too when the score rises by more than 1.
    o->warm_anchor_candidates = 3;
    o->warm_free_starts = 3;
    o->warm_other_anchors = 2;
    o->warm_other_free = 2;
    o->warm_both_torso_cameras = true;
    o->warm_fallback = 1;
    return true;
  }
  if (name == "sparse_hybrid") {  // plcr_hybrid without locality: as many runs, all anchor-free, the same selection
    PresetOptions("sparse_multi", o);
    o->sparse_starts = 16;
    o->run_selection = RunSelection::kPlausible;
    return true;
  }
  if (name == "plcr_multi") {
    PresetOptions("plcr_prior", o);
    o->prior_weight = 20;
    o->locality_sigma = 6;
    o->locality_max_distance = 6;
    o->anchor_candidates = 8;
    return true;
  }
  if (name == "plcr_prior") {
    o->prior_weight = 30;
    o->two_candidate_camera = true;
    o->freeze_scale = false;
    o->anchor_search = AnchorSearch::kAllNodes;
    o->anchor_score = AnchorScore::kMarginalLikelihood;
    o->locality_sigma = 3;
    o->locality_max_distance = 3;
    return true;
  }
  return false;
}

}  // namespace

ReconstructionModel::ReconstructionModel(PoseModel model) : model_(std::move(model)) {
  std::vector<const NodeBlock*> blocks;
  for (const NodeBlock& b : model_.blocks) blocks.push_back(&b);
  for (const CategoryBlock& c : model_.category_blocks) blocks.push_back(&c.block);
  for (const NodeBlock* b : blocks)
    if (b->bases.rows() != kPoseDim || b->bases.cols() > kMaxBlock)
      throw InputError("model", fmt::format("a block of {} x {} bases; at most {} x {} are supported",
                                            b->bases.rows(), b->bases.cols(), kPoseDim, kMaxBlock));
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

namespace {

bool ReconstructOnce(const ReconstructOptions& options, const ReconstructionModel& model, const Observation& input,
                     ReconstructResult* result, const WarmStart* warm_start_in) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("reconstruct options", why);
  Frame frame;
  Eigen::Vector2d low = Eigen::Vector2d::Constant(kInf), high = Eigen::Vector2d::Constant(-kInf);
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = input.weights[l];
    if (!(w > 0)) continue;
    if (!std::isfinite(w) || !input.keypoints_in_image.col(l).allFinite()) {
      Fail(result, "non_finite_input");
      return false;
    }
    frame.joints.push_back(l);
    low = low.cwiseMin(input.keypoints_in_image.col(l));
    high = high.cwiseMax(input.keypoints_in_image.col(l));
  }
  // Pixels are an arbitrary unit: solve with the observed extent near 256 by
  // a power of two (which scales exactly), and scale the camera back at the
  // end. The thresholds inside are then scale-free, and huge coordinates
  // cannot overflow.
  double unit = 1;
  if (!frame.joints.empty() && (high - low).maxCoeff() > 0)
    unit = std::exp2(std::clamp(std::round(std::log2((high - low).maxCoeff() / 256)), -1000.0, 1000.0));
  Observation observation = input;
  observation.keypoints_in_image /= unit;
  WarmStart warm_copy;
  const WarmStart* warm_start = nullptr;
  if (warm_start_in) {
    warm_copy = *warm_start_in;
    warm_copy.camera.scale /= unit;
    warm_copy.camera.translation /= unit;
    warm_start = &warm_copy;
  }
  if (static_cast<int>(frame.joints.size()) < options.min_observed_joints) {
    Fail(result, "too_few_joints");
    return false;
  }
  const int n = static_cast<int>(frame.joints.size());
  frame.sqrt_weight.resize(n);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) {
    const double w = observation.weights[frame.joints[i]];
    frame.sqrt_weight[i] = std::sqrt(w);
    frame.total_weight += w;
    mean += w * observation.keypoints_in_image.col(frame.joints[i]);
  }
  mean /= frame.total_weight;
  frame.target.resize(2 * n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = observation.keypoints_in_image.col(frame.joints[i]) - mean;
    frame.target[2 * i] = frame.sqrt_weight[i] * p.x();
    frame.target[2 * i + 1] = frame.sqrt_weight[i] * p.y();
  }
  frame.target_norm = frame.target.norm();
  frame.centred_mean = CentredJoints(frame, model.model().global_mean);
  // Points that do not span a plane cannot fix a camera.
  {
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d t(frame.target[2 * i], frame.target[2 * i + 1]);
      scatter += t * t.transpose();
    }
    const double trace = scatter.trace();
    if (!std::isfinite(trace)) {  // finite coordinates whose squares overflow
      Fail(result, "non_finite_input");
      return false;
    }
    if (!(trace > 0) || !(scatter.determinant() > 1e-10 * trace * trace)) {
      Fail(result, "degenerate_points");
      return false;
    }
  }

  const bool tree = options.method != ReconstructMethod::kRamakrishna;
  const Dictionary& dictionary = tree ? model.tree_dictionary() : model.category_dictionary();
  if (dictionary.bases.cols() == 0) throw InputError("model", "has no per-category blocks for the ramakrishna method");

  // Initial camera(s): fitted to the mean pose on the torso (Algorithm 1, step 2).
  const JointPositions mean_joints = ToJointPositions(model.model().global_mean);
  std::vector<WeakPerspectiveCamera> cameras;
  {
    std::array<WeakPerspectiveCamera, 2> candidates;
    const int count = options.two_candidate_camera
                          ? PlanarCameraCandidates(mean_joints, observation, TorsoJoints(), &candidates)
                          : 0;
    for (int k = 0; k < count; ++k) cameras.push_back(candidates[k]);
    if (cameras.empty()) {
      Observation torso = observation;
      torso.weights.setZero();
      for (int j : TorsoJoints()) torso.weights[j] = observation.weights[j];
      WeakPerspectiveCamera camera;
      if (FitCamera(mean_joints, torso, &camera) || FitCamera(mean_joints, observation, &camera))
        cameras.push_back(camera);
    }
  }
  if (warm_start) {
    // The previous frame's rotation and translation, but the scale of this
    // frame's torso fit: a scale carried from frame to frame drifts (the pose
    // grows as the scale shrinks) and nothing would pull it back. A camera
    // that is not refined (a known camera) is kept as given.
    WeakPerspectiveCamera warm = warm_start->camera;
    if (!cameras.empty() && options.refine_camera) warm.scale = cameras.front().scale;
    // The other reading: the torso camera farthest from the previous rotation.
    std::vector<WeakPerspectiveCamera> others;
    if (options.warm_other_anchors + options.warm_other_free > 0 && cameras.size() == 2) {
      auto angle = [&](const WeakPerspectiveCamera& c) { return (c.rotation.transpose() * warm.rotation).trace(); };
      if (options.warm_both_torso_cameras)
        others = cameras;
      else
        others.push_back(angle(cameras[0]) < angle(cameras[1]) ? cameras[0] : cameras[1]);
    }
    cameras.assign(1, warm);
    cameras.insert(cameras.end(), others.begin(), others.end());
  }
  if (cameras.empty()) {
    Fail(result, "no_camera");
    return false;
  }
  Solver solver{options, model, observation, frame, dictionary};
  // The PMP runs: per camera, around the best anchors (plcr) or from the
  // s-th best first basis (the anchor-free methods, and plcr's free_starts).
  struct Task {
    size_t camera_index;
    int anchor;  // -1 - s: anchor-free, starting from the s-th best first basis
    WeakPerspectiveCamera start;
    std::vector<int> path;
    double score = 0;  // the anchor's score (joint pooling)
  };
  std::vector<Task> tasks;
  auto prior_scale2_of = [&](size_t k) { return options.prior_weight * cameras[k].scale * cameras[k].scale; };
  for (size_t k = 0; k < cameras.size(); ++k) {
    solver.prior_scale2 = prior_scale2_of(k);
    // With a warm start, cameras 1 (and 2) are the other readings (warm_other_*).
    const bool other = warm_start && k >= 1;
    if (options.method != ReconstructMethod::kPlcr) {
      const int starts = other ? std::max(1, options.warm_other_free) : options.sparse_starts;
      for (int start = 0; start < starts; ++start) tasks.push_back({k, -1 - start, cameras[k], {}});
      continue;
    }
    const int anchor_candidates = other ? options.warm_other_anchors : options.anchor_candidates;
    const int free_starts = other ? options.warm_other_free : options.free_starts;
    const Eigen::Matrix<double, 2, 3> m = cameras[k].Projection();
    const TargetVector y = frame.target - ProjectCentred(frame, m, model.model().global_mean);
    std::vector<int> path;
    const auto scored = anchor_candidates > 0 ? solver.ScoreAnchors(m, y, other ? nullptr : warm_start, &path)
                                              : std::vector<std::pair<double, int>>{};
    std::vector<Task> anchored;
    if (options.anchor_refine > 0 && options.refine_camera) {
      // Rescore the best nodes, each at a camera fitted to its own block,
      // and start each anchor's PMP from its camera.
      const size_t count = std::min(scored.size(), static_cast<size_t>(options.anchor_refine_nodes));
      for (size_t a = 0; a < count; ++a) {
        WeakPerspectiveCamera camera = cameras[k];
        const double score = solver.RefinedNodeScore(scored[a].second, options.anchor_refine, &camera);
        anchored.push_back({k, scored[a].second, camera, {}, std::isfinite(score) ? score : kInf});
      }
      std::stable_sort(anchored.begin(), anchored.end(), [](const Task& a, const Task& b) { return a.score < b.score; });
    } else {
      for (const auto& [score, node] : scored) anchored.push_back({k, node, cameras[k], {}, score});
    }
    // Joint pooling keeps every scored anchor for the ranking below.
    if (!options.joint_anchors && static_cast<int>(anchored.size()) > anchor_candidates)
      anchored.resize(anchor_candidates);
    for (size_t a = 0; a < anchored.size(); ++a)
      anchored[a].path = a == 0 && options.anchor_refine == 0 ? path : model.model().PathFromRoot(anchored[a].anchor);
    tasks.insert(tasks.end(), anchored.begin(), anchored.end());
    // Anchor-free runs competing with the anchored ones on the objective.
    for (int start = 0; start < free_starts; ++start) tasks.push_back({k, -1 - start, cameras[k], {}, -kInf});
  }
  if (options.method == ReconstructMethod::kPlcr && options.joint_anchors) {
    // The best anchor_candidates x (number of cameras) (camera, anchor)
    // pairs over all cameras (the scores of both torso cameras share a scale).
    std::stable_sort(tasks.begin(), tasks.end(), [](const Task& a, const Task& b) { return a.score < b.score; });
    const size_t keep = static_cast<size_t>(options.anchor_candidates) * cameras.size() +
                        static_cast<size_t>(options.free_starts) * cameras.size();
    if (tasks.size() > keep) tasks.resize(keep);
  }
  // Every task's run, in the task order (so the result does not depend on how
  // they were scheduled); with parallel_runs, in the caller's TBB arena, each
  // camera's runs from a solver of their own (its prior scale), the Gram cache
  // filled before so that the runs only read it.
  std::vector<Solver::Run> task_runs(tasks.size());
  auto run_task = [&](const Solver& s, size_t i) {
    const Task& task = tasks[i];
    task_runs[i] = task.anchor >= 0 ? s.Solve(task.start, task.anchor, task.path)
                                    : s.Solve(task.start, -1, task.path, -1 - task.anchor);
  };
  if (options.parallel_runs && tasks.size() > 1) {
    solver.EnsureAllGrams();
    std::vector<Solver> solvers(cameras.size(), solver);
    for (size_t k = 0; k < cameras.size(); ++k) solvers[k].prior_scale2 = prior_scale2_of(k);
    ParallelForInCurrentArena(static_cast<int>(tasks.size()),
                              [&](int i) { run_task(solvers[tasks[i].camera_index], static_cast<size_t>(i)); });
  } else {
    for (size_t i = 0; i < tasks.size(); ++i) {
      solver.prior_scale2 = prior_scale2_of(tasks[i].camera_index);
      run_task(solver, i);
    }
  }
  std::vector<Solver::Run> runs;
  std::vector<int> run_of;  // per run: its place among its camera's tasks
  std::vector<int> tasks_per_camera(cameras.size(), 0);
  for (size_t i = 0; i < tasks.size(); ++i) {
    const Task& task = tasks[i];
    const int place = tasks_per_camera[task.camera_index]++;
    Solver::Run& run = task_runs[i];
    if (task.anchor < -1 && run.result.termination == "no_more_bases" && run.result.selected_bases.empty()) continue;
    run.result.camera_candidate = static_cast<int>(task.camera_index);
    runs.push_back(std::move(run));
    run_of.push_back(place);
  }
  // The lowest score (options.run_selection) wins; ties keep the task order.
  std::vector<double> scores(runs.size());
  const double target_norm2 = frame.target_norm * frame.target_norm;
  for (size_t i = 0; i < runs.size(); ++i) {
    const Solver::Run& run = runs[i];
    double score = run.objective;
    if (options.run_selection == RunSelection::kPlausible) {
      score = std::log(std::max(run.objective / target_norm2, 1e-12));
      if (options.bone_weight > 0)
        score += options.bone_weight * std::log(std::max(model.BoneLengthDeviation(run.result.joints_in_model), 1e-9));
      if (options.density_weight > 0)
        score += options.density_weight * model.TreeNegLogDensity(ToPoseVector(run.result.joints_in_model)) / kPoseDim;
    }
    scores[i] = std::isnan(score) ? kInf : score;
  }
  std::vector<size_t> order(runs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] < scores[b]; });
  std::vector<PoseHypothesis> hypotheses;
  for (size_t i = 0; i < order.size() && static_cast<int>(i) < options.max_hypotheses; ++i) {
    const Solver::Run& run = runs[order[i]];
    PoseHypothesis h;
    h.joints_in_model = run.result.joints_in_model;
    h.camera = run.result.camera;
    h.camera.scale *= unit;
    h.camera.translation *= unit;
    h.objective = run.objective / target_norm2;
    h.score = scores[order[i]];
    h.relative_error = run.result.relative_error;
    h.anchor_node = run.result.anchor_node;
    h.camera_candidate = run.result.camera_candidate;
    h.run = run_of[order[i]];
    hypotheses.push_back(h);
  }
  Solver::Run best = runs.empty() ? Solver::Run{} : std::move(runs[order.front()]);
  *result = std::move(best.result);
  result->hypotheses = std::move(hypotheses);
  result->score = runs.empty() ? kInf : scores[order.front()];
  result->pmp_runs = static_cast<int>(tasks.size());
  result->search = warm_start ? SearchKind::kWarm : SearchKind::kCold;
  result->camera.scale *= unit;
  result->camera.translation *= unit;
  result->reprojection_rmse *= unit;
  if (!result->joints_in_model.allFinite() || !result->coefficients.allFinite() ||
      !(std::isfinite(result->camera.scale) && result->camera.scale > 0) || !result->camera.rotation.allFinite() ||
      !result->camera.translation.allFinite() || !std::isfinite(result->reprojection_rmse)) {
    Fail(result, "degenerate_points");
    return false;
  }
  return true;
}

}  // namespace

namespace {

bool ReconstructWithBody(const ReconstructOptions& options, const ReconstructionModel& model,
                         const Observation& observation, ReconstructResult* result, const WarmStart* warm_start) {
  if (options.body_passes == 0) return ReconstructOnce(options, model, observation, result, warm_start);
  std::string why;
  if (!options.Check(&why)) throw OptionError("reconstruct options", why);
  if (!ReconstructOnce(options, model, observation, result, warm_start)) return false;
  for (int pass = 0; pass < options.body_passes; ++pass) {
    const BodyScales body = FitBodyScales(result->joints_in_model, result->camera, observation, options.body);
    ReconstructResult again;
    const Observation moved = ToModelBody(observation, result->joints_in_model, result->camera, body);
    if (!ReconstructOnce(options, model, moved, &again, warm_start)) {
      result->pmp_runs += again.pmp_runs;
      break;  // keep the last good one
    }
    again.pmp_runs += result->pmp_runs;
    *result = std::move(again);
  }
  // The person's proportions, the camera's translation refitted to them.
  Eigen::Vector2d waist_in_image;
  const BodyScales body =
      FitBodyScales(result->joints_in_model, result->camera, observation, options.body, &waist_in_image);
  result->joints_in_model = ScaleBones(result->joints_in_model, BoneScales(body));
  result->camera.translation = waist_in_image - result->camera.Projection() * result->joints_in_model.col(kWaist);
  result->body_scales = body;
  const double error = ReprojectionError(result->camera, result->joints_in_model, observation);
  double weight = 0;
  for (int l = 0; l < kNumJoints; ++l) weight += observation.weights[l] > 0 ? observation.weights[l] : 0.0;
  if (weight > 0) {
    const double rmse = std::sqrt(error / weight);
    if (result->reprojection_rmse > 0) result->relative_error *= rmse / result->reprojection_rmse;
    result->reprojection_rmse = rmse;
  }
  return true;
}

// Every pass of one search: with keypoint offsets, a first pass for the
// camera, the detector's points moved to the model's joints and a second pass
// warm started from the first; then the body passes (ReconstructWithBody).
bool ReconstructPasses(const ReconstructOptions& options, const ReconstructionModel& model,
                       const Observation& observation, ReconstructResult* result, const WarmStart* warm_start) {
  if (!options.keypoint_offsets || options.keypoint_offsets->IsZero())
    return ReconstructWithBody(options, model, observation, result, warm_start);
  // First pass: the camera. Then the detector's points moved to the model's joints.
  if (!ReconstructOnce(options, model, observation, result, warm_start)) return false;
  const Observation moved = ToModelJoints(observation, result->camera, *options.keypoint_offsets);
  WarmStart first;
  first.anchor_node = result->anchor_node;
  first.camera = result->camera;
  const SearchKind search = result->search;
  const int first_runs = result->pmp_runs;
  ReconstructResult again;
  if (!ReconstructWithBody(options, model, moved, &again, &first)) {
    result->pmp_runs += again.pmp_runs;
    return true;  // keep the first pass
  }
  *result = std::move(again);
  result->search = search;
  result->pmp_runs += first_runs;
  return true;
}

}  // namespace

bool Reconstruct(const ReconstructOptions& options, const ReconstructionModel& model, const Observation& observation,
                 ReconstructResult* result, const WarmStart* warm_start) {
  if (!warm_start) return ReconstructPasses(options, model, observation, result, nullptr);
  std::string why;
  if (!options.Check(&why)) throw OptionError("reconstruct options", why);
  ReconstructOptions warm_options = options;
  if (options.warm_anchor_candidates > 0) warm_options.anchor_candidates = options.warm_anchor_candidates;
  if (options.warm_free_starts >= 0) warm_options.free_starts = options.warm_free_starts;
  ReconstructResult warm;
  bool warm_ok;
  if (options.keypoint_offsets && !options.keypoint_offsets->IsZero()) {
    // The previous frame's camera moves the detector's points: one pass.
    const Observation moved = ToModelJoints(observation, warm_start->camera, *options.keypoint_offsets);
    warm_ok = ReconstructWithBody(warm_options, model, moved, &warm, warm_start);
  } else {
    warm_ok = ReconstructWithBody(warm_options, model, observation, &warm, warm_start);
  }
  warm.search = SearchKind::kWarm;
  const bool bounded = std::isfinite(warm_start->score) && !std::isinf(options.warm_fallback);
  if (warm_ok && !(bounded && warm.score > warm_start->score + options.warm_fallback)) {
    *result = std::move(warm);
    return true;
  }
  ReconstructResult cold;
  const bool cold_ok = ReconstructPasses(options, model, observation, &cold, nullptr);
  const int all_runs = warm.pmp_runs + cold.pmp_runs;
  if (cold_ok && (!warm_ok || !(warm.score <= cold.score))) {
    *result = std::move(cold);
  } else if (warm_ok) {
    *result = std::move(warm);
  } else {
    *result = std::move(cold);
    result->pmp_runs = all_runs;
    return false;
  }
  result->search = SearchKind::kWarmThenCold;
  result->pmp_runs = all_runs;
  return true;
}

}  // namespace plcr
