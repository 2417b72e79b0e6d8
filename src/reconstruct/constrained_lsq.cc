#include "reconstruct/constrained_lsq.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>

namespace plcr {

ConstrainedLsqResult LeastSquaresOnSphere(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, double radius) {
  const Eigen::Index n = a.cols();
  ConstrainedLsqResult result;
  result.x = Eigen::VectorXd::Zero(n);
  if (n == 0) return result;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a.transpose() * a);
  const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
  const Eigen::VectorXd c = eig.eigenvectors().transpose() * (a.transpose() * b);
  const double r2 = radius * radius;
  auto norm2 = [&](double mu) {
    double s = 0;
    for (Eigen::Index i = 0; i < n; ++i) s += c[i] * c[i] / ((lambda[i] + mu) * (lambda[i] + mu));
    return s;
  };
  const double lower = -lambda[0];
  const double scale = std::max(1.0, std::abs(lambda[n - 1]));
  const double tiny = 1e-13 * scale;
  // The hard case (and the nearly hard one, where the root sits closer to the
  // pole -lambda_0 than doubles can tell): even at mu -> -lambda_0 the norm
  // stays below the radius. Then mu = -lambda_0 and the rest of the radius
  // goes along the smallest eigenvector(s).
  const double pole_step = 1e-15 * std::max(std::abs(lower), 1.0) + 1e-300;
  if (norm2(lower + pole_step) <= r2) {
    double partial = 0;
    Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd degenerate = Eigen::VectorXd::Zero(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (lambda[i] - lambda[0] > tiny) {
        y[i] = c[i] / (lambda[i] - lambda[0]);
        partial += y[i] * y[i];
      } else {
        degenerate[i] = c[i];
      }
    }
    if (partial <= r2) {
      if (degenerate.norm() > 0)
        degenerate.normalize();
      else
        degenerate[0] = 1;
      y += std::sqrt(r2 - partial) * degenerate;
      result.x = eig.eigenvectors() * y;
      result.multiplier = lower;
      result.hard_case = true;
      return result;
    }
  }
  // f(mu) = ||x(mu)||^2 - r^2 decreases on (lower, inf); bracket its root.
  double lo = lower, hi = lower + std::max(1.0, std::abs(lower));
  while (norm2(hi) > r2) {
    hi = lower + 2 * (hi - lower);
    if (!std::isfinite(hi)) break;
  }
  lo = lower + pole_step;  // f(lo) > 0 here (checked above)
  double mu = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    result.iterations = it + 1;
    const double f = norm2(mu) - r2;
    if (f > 0)
      lo = mu;
    else
      hi = mu;
    // Newton on 1/||x|| - 1/r (nearly linear in mu), kept inside the bracket.
    double s = 0, ds = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double t = lambda[i] + mu;
      s += c[i] * c[i] / (t * t);
      ds += -2 * c[i] * c[i] / (t * t * t);
    }
    const double phi = 1.0 / std::sqrt(s) - 1.0 / radius;
    const double dphi = -0.5 * ds / (s * std::sqrt(s));
    double next = mu - phi / dphi;
    if (!(next > lo && next < hi) || !std::isfinite(next)) next = 0.5 * (lo + hi);
    if (std::abs(next - mu) <= 1e-15 * std::max(1.0, std::abs(mu)) || hi - lo <= 1e-15 * std::max(1.0, std::abs(mu))) {
      mu = next;
      break;
    }
    mu = next;
  }
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) y[i] = c[i] / (lambda[i] + mu);
  result.x = eig.eigenvectors() * y;
  result.multiplier = mu;
  return result;
}

bool LeastSquaresOnEllipsoid(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::MatrixXd& c,
                             const Eigen::VectorXd& d, double e, double target, Eigen::VectorXd* x) {
  Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success) {
    Eigen::MatrixXd ridged = c;
    ridged.diagonal().array() += 1e-10 * std::max(1.0, c.diagonal().maxCoeff());
    llt.compute(ridged);
    if (llt.info() != Eigen::Success) return false;
  }
  // x^T C x + 2 d^T x + e = |L^T x + L^-1 d|^2 - d^T C^-1 d + e: with
  // y = L^T x + L^-1 d the constraint is |y|^2 = rho^2.
  const Eigen::VectorXd linv_d = llt.matrixL().solve(d);
  const double rho2 = target + linv_d.squaredNorm() - e;
  if (!(rho2 > 0)) return false;
  // x = L^-T (y - L^-1 d); A x - b = (A L^-T) y - (b + A L^-T L^-1 d).
  const Eigen::MatrixXd a_t = llt.matrixL().solve(a.transpose()).transpose();  // A L^-T = (L^-1 A^T)^T
  const Eigen::VectorXd rhs = b + a_t * linv_d;
  const ConstrainedLsqResult y = LeastSquaresOnSphere(a_t, rhs, std::sqrt(rho2));
  *x = llt.matrixU().solve(y.x - linv_d);
  return x->allFinite();
}

}  // namespace plcr
