// GoogleMock matchers for Eigen values:
//   EXPECT_THAT(fitted.waist_in_camera, IsNearMatrix(truth.waist_in_camera, 1e-4));
// passes when the two have the same shape and the largest absolute difference of
// their coefficients is at most tol; a failure prints both, the difference and
// where it is largest.
#pragma once

#include <Eigen/Core>
#include <gmock/gmock.h>

#include <sstream>

namespace plcr::test {

template <typename Expected>
class IsNearMatrixMatcher {
 public:
  using is_gtest_matcher = void;
  IsNearMatrixMatcher(Expected expected, double tol) : expected_(std::move(expected)), tol_(tol) {}

  template <typename Actual>
  bool MatchAndExplain(const Actual& actual, std::ostream* why) const {
    if (actual.rows() != expected_.rows() || actual.cols() != expected_.cols()) {
      if (why) *why << "of shape " << actual.rows() << "x" << actual.cols();
      return false;
    }
    if (actual.size() == 0) return true;
    const auto difference = (actual.template cast<double>() - expected_.template cast<double>()).eval();
    Eigen::Index row = 0, col = 0;
    const double largest = difference.cwiseAbs().maxCoeff(&row, &col);
    if (why) {
      const Eigen::IOFormat one_line(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]");
      *why << "is\n"
           << actual.format(one_line) << "\nthe largest difference " << largest << " at (" << row << ", " << col << ")";
    }
    return largest <= tol_;  // false for NaN too
  }
  void DescribeTo(std::ostream* os) const {
    const Eigen::IOFormat one_line(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]");
    *os << "is within " << tol_ << " of\n" << expected_.format(one_line);
  }
  void DescribeNegationTo(std::ostream* os) const { *os << "is not within " << tol_ << " of the expected value"; }

 private:
  Expected expected_;
  double tol_;
};

template <typename Derived>
auto IsNearMatrix(const Eigen::DenseBase<Derived>& expected, double tol) {
  using Plain = typename Derived::PlainObject;
  return IsNearMatrixMatcher<Plain>(Plain(expected.derived()), tol);
}

}  // namespace plcr::test
