// Least squares with one quadratic equality constraint (Gander 1981):
//   min ||A x - b||^2  s.t.  ||x|| = radius,
// through the secular equation sum_i c_i^2 / (lambda_i + mu)^2 = radius^2 on
// the eigen-decomposition of A^T A, solved in double precision by
// bracketing (bisection safeguarding Newton), not by polynomial roots.
#pragma once

#include <Eigen/Core>

namespace plcr {

struct ConstrainedLsqResult {
  Eigen::VectorXd x;
  double multiplier = 0.0;  // mu of (A^T A + mu I) x = A^T b
  int iterations = 0;
  bool hard_case = false;  // the solution needed the null direction of the smallest eigenvalue
};

ConstrainedLsqResult LeastSquaresOnSphere(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, double radius);

// The general form used by the limb-length constraint:
//   min ||A x - b||^2  s.t.  x^T C x + 2 d^T x + e = target,
// with C symmetric positive definite (a small ridge is added when it is not).
// Returns false when the constraint cannot be met (its minimum exceeds target).
bool LeastSquaresOnEllipsoid(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::MatrixXd& c,
                             const Eigen::VectorXd& d, double e, double target, Eigen::VectorXd* x);

}  // namespace plcr
