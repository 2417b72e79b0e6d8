// Internal to src/reconstruct (included by pmp_solver.h and reconstruct.cc
// only): one frame's observed joints and the small stack-allocated linear
// algebra of the PMP solver (projections of poses and bases, Cholesky, ridge).
#pragma once

#include "reconstruct/reconstruct.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace plcr::pmp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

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
  std::vector<int> joints;                                                 // observed joints
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kNumJoints, 1> sqrt_weight;  // per observed joint
  double total_weight = 0;
  TargetVector target;  // c(p): sqrt-weighted, weighted-centred 2D points (2L)
  double target_norm = 0;
  // The mean pose's observed joints, weighted-centred and sqrt-weighted: c(M mean) = M centred_mean.
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> centred_mean;
};

// The observed joints of a pose, weighted-centred and sqrt-weighted (3 x L):
// c(M pose) = M CentredJoints(pose), column by column.
inline Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> CentredJoints(const Frame& f,
                                                                                const PoseVector& pose) {
  const int n = static_cast<int>(f.joints.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) mean += f.sqrt_weight[i] * f.sqrt_weight[i] * pose.segment<3>(3 * f.joints[i]);
  mean /= f.total_weight;
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints> x(3, n);
  for (int i = 0; i < n; ++i) x.col(i) = f.sqrt_weight[i] * (pose.segment<3>(3 * f.joints[i]) - mean);
  return x;
}

// M x, column by column, as a 2L vector (x from CentredJoints).
inline TargetVector ProjectColumns(const Eigen::Matrix<double, 2, 3>& m,
                                   const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumJoints>& x) {
  TargetVector out(2 * x.cols());
  Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kNumJoints>>(out.data(), 2, x.cols()).noalias() =
      m.lazyProduct(x);
  return out;
}

// c(M x): the projection of a 54-vector, weighted-centred and sqrt-weighted,
// over the observed joints. This is what the residual is made of once T is
// solved for (T = weighted mean), so T never appears explicitly.
inline void ProjectCentred(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const double* pose, double* out) {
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

inline TargetVector ProjectCentred(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const PoseVector& pose) {
  TargetVector out(2 * f.joints.size());
  ProjectCentred(f, m, pose.data(), out.data());
  return out;
}

// The 54-vector g with c(M x) . r = x . g for every pose x, for a residual
// r that is weighted-centred and sqrt-weighted like c(.) (its joints' sqrt-weighted sum is 0).
inline PoseVector PullBack(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const TargetVector& r) {
  PoseVector g = PoseVector::Zero();
  for (size_t i = 0; i < f.joints.size(); ++i) {
    const double rx = f.sqrt_weight[i] * r[2 * i], ry = f.sqrt_weight[i] * r[2 * i + 1];
    g.segment<3>(3 * f.joints[i]) = m.row(0).transpose() * rx + m.row(1).transpose() * ry;
  }
  return g;
}

// <Q, G> for a symmetric 3 x 3 Q and a symmetric G stored as xx yy zz xy xz yz.
inline double SymmetricInner(const Eigen::Matrix3d& q, const std::array<double, 6>& g) {
  return q(0, 0) * g[0] + q(1, 1) * g[1] + q(2, 2) * g[2] + 2 * (q(0, 1) * g[3] + q(0, 2) * g[4] + q(1, 2) * g[5]);
}

// c(M b_j) for the bases listed (2L x count, count <= kMaxBlock): each
// basis's joints projected, weighted-centred and sqrt-weighted, as ProjectCentred.
inline void ProjectBases(const Frame& f, const Eigen::Matrix<double, 2, 3>& m, const Dictionary& d, const int* indices,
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
inline void Combine(const double* base, const double* const* columns, const double* w, int count, int length,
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
inline bool CholeskySolve(SmallMatrix* s, SmallVector* b) {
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
inline double LargestDiagonal(const SmallMatrix& m) {
  double largest = 1.0;
  for (Eigen::Index i = 0; i < m.rows(); ++i) largest = std::max(largest, m(i, i));
  return largest;
}

// Ridge solve: min |A w - y|^2 + sum_j prior_j w_j^2; `gram` gets A^T A.
inline SmallVector SolveRidge(const ProjectedBases& a, const TargetVector& y, const SmallVector& prior,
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

}  // namespace plcr::pmp
