// Numerical robustness sweep (docs/development.md "Numerical robustness"): every method on
// degenerate and extreme observations. The invariant: Reconstruct never
// throws on data, and either succeeds with a finite pose, camera and error,
// or fails with a NaN pose and a stated reason; no NaN or inf escapes into a
// pose that is not marked failed.
#include "reconstruct/methods.h"
#include "reconstruct/reconstruct.h"
#include "../common/synthetic_model.h"
#include "skeleton/synthetic.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>

namespace plcr {
namespace {

using test::SyntheticModel;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Case {
  std::string name;
  Observation observation;
};

WeakPerspectiveCamera SweepCamera(double azimuth, double scale, Eigen::Vector2d offset) {
  WeakPerspectiveCamera c;
  c.rotation = Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.rotation.row(1) *= -1;
  c.rotation.row(2) = c.rotation.row(0).cross(c.rotation.row(1));
  c.scale = scale;
  c.translation = offset;
  return c;
}

std::vector<Case> SweepCases() {
  std::vector<Case> cases;
  std::mt19937_64 rng(77);
  const JointPositions pose = SyntheticPose(SyntheticPoseAngles{});
  auto projected = [&](double scale, Eigen::Vector2d offset) {
    Observation o;
    o.keypoints_in_image = SweepCamera(0.6, scale, offset).Project(pose);
    return o;
  };
  auto add = [&](std::string name, Observation o) { cases.push_back({std::move(name), std::move(o)}); };

  // All points identical, at several places.
  for (double at : {0.0, 1.0, -3e5, 1e12}) {
    Observation o;
    o.keypoints_in_image.setConstant(at);
    add(fmt::format("identical at {}", at), o);
  }
  // Collinear: exactly, along a few directions, and nearly (off the line by a hair).
  for (double angle : {0.0, 0.7, 1.5707963267948966}) {
    Observation o;
    for (int l = 0; l < kNumJoints; ++l)
      o.keypoints_in_image.col(l) = 7.0 * l * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    add(fmt::format("collinear {}", angle), o);
    for (double hair : {1e-12, 1e-6}) {
      Observation n = o;
      n.keypoints_in_image(1, 3) += hair;
      add(fmt::format("nearly collinear {} +{}", angle, hair), n);
    }
  }
  // Only k joints observed (0 to 6), in several choices.
  for (int k = 0; k <= 6; ++k)
    for (int choice = 0; choice < 3; ++choice) {
      Observation o = projected(1.7, {320, 240});
      std::vector<int> order(kNumJoints);
      for (int l = 0; l < kNumJoints; ++l) order[l] = l;
      std::shuffle(order.begin(), order.end(), rng);
      o.weights.setZero();
      for (int i = 0; i < k; ++i) o.weights[order[i]] = 1;
      add(fmt::format("{} observed joints ({})", k, choice), o);
    }
  // Two distinct points only, every joint observed.
  {
    Observation o;
    for (int l = 0; l < kNumJoints; ++l)
      o.keypoints_in_image.col(l) = l % 2 ? Eigen::Vector2d(10, 20) : Eigen::Vector2d(30, 5);
    add("two distinct points", o);
  }
  // Extreme scales and offsets of a real pose.
  for (double scale : {1e-12, 1e-6, 1e-2, 1e2, 1e6, 1e12})
    for (double offset : {0.0, 1e6, -1e12})
      add(fmt::format("scale {} offset {}", scale, offset), projected(scale, {offset, -offset}));
  // Denormal and overflowing magnitudes.
  add("denormal coordinates", projected(1e-310, {0, 0}));
  add("coordinates near the overflow", projected(1e150, {0, 0}));
  add("coordinates of 1e300", projected(1e300, {0, 0}));
  // Extreme and uneven weights.
  for (double w : {1e-300, 1e-12, 1e12, 1e300}) {
    Observation o = projected(1.7, {320, 240});
    o.weights.setConstant(w);
    add(fmt::format("weights {}", w), o);
    o.weights[0] = 1;
    add(fmt::format("weights {} with one 1", w), o);
  }
  // Non-finite values: in an unobserved joint (ignored), in an observed one (refused).
  for (double bad : {kNaN, kInfinity, -kInfinity}) {
    Observation o = projected(1.7, {320, 240});
    o.keypoints_in_image(0, 5) = bad;
    add(fmt::format("{} in an observed joint", bad), o);
    o.weights[5] = 0;
    add(fmt::format("{} in an unobserved joint", bad), o);
    Observation w = projected(1.7, {320, 240});
    w.weights[2] = bad;
    add(fmt::format("weight {}", bad), w);
  }
  // Random junk: uniform noise over a huge range with random weights.
  for (int i = 0; i < 20; ++i) {
    std::uniform_real_distribution<double> exponent(-8, 8), unit(-1, 1), weight(0, 1);
    Observation o;
    const double range = std::pow(10.0, exponent(rng));
    for (int l = 0; l < kNumJoints; ++l) {
      o.keypoints_in_image.col(l) << range * unit(rng), range * unit(rng);
      o.weights[l] = weight(rng) < 0.3 ? 0.0 : std::pow(10.0, exponent(rng));
    }
    add(fmt::format("random junk {}", i), o);
  }
  return cases;
}

void ExpectFiniteOrFailed(const ReconstructResult& r, const std::string& what) {
  static const std::set<std::string> kFailures = {"too_few_joints", "non_finite_input", "degenerate_points",
                                                  "no_camera"};
  static const std::set<std::string> kSuccesses = {"tolerance", "max_bases", "no_more_bases"};
  if (r.success) {
    EXPECT_TRUE(kSuccesses.count(TerminationName(r.termination))) << what << ": " << TerminationName(r.termination);
    EXPECT_TRUE(r.joints_in_model.allFinite()) << what;
    EXPECT_TRUE(std::isfinite(r.camera.scale) && r.camera.scale > 0) << what << ": scale " << r.camera.scale;
    EXPECT_TRUE(r.camera.rotation.allFinite()) << what;
    EXPECT_TRUE(r.camera.translation.allFinite()) << what;
    EXPECT_TRUE(std::isfinite(r.reprojection_rmse)) << what;
    EXPECT_TRUE(r.coefficients.allFinite()) << what;
  } else {
    EXPECT_TRUE(kFailures.count(TerminationName(r.termination))) << what << ": " << TerminationName(r.termination);
    EXPECT_TRUE(r.joints_in_model.array().isNaN().all()) << what;
  }
}

TEST(ReconstructRobustness, EveryMethodOnDegenerateAndExtremeInputs) {
  const ReconstructionModel& model = SyntheticModel();
  const std::vector<Case> cases = SweepCases();
  int successes = 0, failures = 0;
  std::vector<std::string> methods = {"plcr_lambda_0.1", "default"};
  for (const MethodPreset& m : MethodPresets()) methods.push_back(m.name);
  for (const std::string& method : methods) {
    ReconstructOptions options;
    ASSERT_TRUE(ReconstructOptionsForMethod(method, &options)) << method;
    for (const Case& c : cases) {
      const std::string what = method + ", " + c.name;
      ReconstructResult r;
      bool ok = false;
      ASSERT_NO_THROW(ok = Reconstruct(options, model, c.observation, &r)) << what;
      EXPECT_EQ(ok, r.success) << what;
      ExpectFiniteOrFailed(r, what);
      (ok ? successes : failures)++;
      // The same frame warm-started from its own result, and from a wild camera.
      if (ok) {
        WarmStart warm{r.anchor_node, r.camera};
        ReconstructResult again;
        ASSERT_NO_THROW(Reconstruct(options, model, c.observation, &again, &warm)) << what;
        ExpectFiniteOrFailed(again, what + " (warm)");
      }
      WarmStart wild{model.model().NumNodes() - 1, SweepCamera(2.0, 1e-9, {1e9, -1e9})};
      ReconstructResult wild_result;
      ASSERT_NO_THROW(Reconstruct(options, model, c.observation, &wild_result, &wild)) << what;
      ExpectFiniteOrFailed(wild_result, what + " (wild warm start)");
    }
  }
  // The sweep exercises both outcomes (a sweep where everything fails proves nothing).
  EXPECT_GT(successes, 100);
  EXPECT_GT(failures, 100);
}

// The cases that must fail do, for every method, with the reason.
TEST(ReconstructRobustness, RefusalsNameTheirReason) {
  const ReconstructionModel& model = SyntheticModel();
  for (const std::string method : {"plcr", "ramakrishna", "default"}) {
    ReconstructOptions options;
    ASSERT_TRUE(ReconstructOptionsForMethod(method, &options));
    for (const Case& c : SweepCases()) {
      ReconstructResult r;
      Reconstruct(options, model, c.observation, &r);
      if (c.name.rfind("identical", 0) == 0 || c.name.rfind("collinear", 0) == 0 || c.name == "two distinct points") {
        EXPECT_EQ(std::string(TerminationName(r.termination)), "degenerate_points") << method << ", " << c.name;
      }
      if (c.name.find("in an observed joint") != std::string::npos) {
        EXPECT_EQ(std::string(TerminationName(r.termination)), "non_finite_input") << method << ", " << c.name;
      }
      if (c.name.find("observed joints") != std::string::npos && c.name[0] < '5') {
        EXPECT_EQ(std::string(TerminationName(r.termination)), "too_few_joints") << method << ", " << c.name;
      }
      if (c.name.find("in an unobserved joint") != std::string::npos) {
        EXPECT_TRUE(r.success) << method << ", " << c.name << ": " << TerminationName(r.termination);
      }
    }
  }
}

// Pixels are an arbitrary unit: the same view at another image scale and
// offset gives the same 3D pose and a camera scaled alike.
TEST(ReconstructRobustness, ImageScaleAndOffsetChangeNothingButTheCamera) {
  const ReconstructionModel& model = SyntheticModel();
  std::mt19937_64 rng(5);
  const auto poses = SyntheticMotion(SyntheticFamily::kJump, 3, rng);
  for (const std::string method : {"plcr", "ramakrishna", "sparse_prior", "default"}) {
    ReconstructOptions options;
    ASSERT_TRUE(ReconstructOptionsForMethod(method, &options));
    for (size_t i = 0; i < poses.size(); ++i) {
      Observation base;
      base.keypoints_in_image = SweepCamera(0.5 + i, 1.7, {320, 240}).Project(poses[i]);
      ReconstructResult reference;
      ASSERT_TRUE(Reconstruct(options, model, base, &reference)) << method;
      for (double k : {1e-6, 1e-3, 1e3, 1e6}) {
        Observation scaled = base;
        scaled.keypoints_in_image = (k * base.keypoints_in_image).colwise() + Eigen::Vector2d(5e3, -7e3);
        ReconstructResult r;
        ASSERT_TRUE(Reconstruct(options, model, scaled, &r)) << method << " x" << k;
        const double size = reference.joints_in_model.norm();
        EXPECT_LT((r.joints_in_model - reference.joints_in_model).norm(), 1e-6 * size) << method << " x" << k;
        EXPECT_NEAR(r.camera.scale / reference.camera.scale, k, 1e-6 * k) << method;
        EXPECT_NEAR(r.reprojection_rmse / std::max(reference.reprojection_rmse, 1e-300), k, 1e-3 * k) << method;
      }
    }
  }
}

}  // namespace
}  // namespace plcr
