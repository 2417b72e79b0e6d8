// One Euro filter (Casiez, Roussel, Vogel, CHI 2012): an adaptive low-pass
// filter, smoothing hard when a signal is slow and little when it is fast.
#pragma once

#include <numbers>
#include <cmath>

namespace plcr {

struct OneEuroParameters {
  double min_cutoff = 1.0;  // Hz: smoothing at rest (lower = smoother)
  double beta = 0.01;       // speed coefficient (higher = less lag when moving fast)
  double derivative_cutoff = 1.0;
};

class OneEuroFilter {
 public:
  explicit OneEuroFilter(const OneEuroParameters& p = {}) : p_(p) {}
  void Reset() { initialized_ = false; }
  double Filter(double value, double dt) {
    if (!initialized_ || !(dt > 0)) {
      initialized_ = true;
      previous_ = value;
      derivative_ = 0;
      return value;
    }
    const double raw_derivative = (value - previous_) / dt;
    derivative_ = Smooth(raw_derivative, derivative_, Alpha(p_.derivative_cutoff, dt));
    const double cutoff = p_.min_cutoff + p_.beta * std::abs(derivative_);
    previous_ = Smooth(value, previous_, Alpha(cutoff, dt));
    return previous_;
  }

 private:
  static double Alpha(double cutoff, double dt) {
    const double tau = 1.0 / (2 * std::numbers::pi * cutoff);
    return 1.0 / (1.0 + tau / dt);
  }
  static double Smooth(double x, double previous, double alpha) { return alpha * x + (1 - alpha) * previous; }
  OneEuroParameters p_;
  bool initialized_ = false;
  double previous_ = 0, derivative_ = 0;
};

}  // namespace plcr
