// The choice among PMP runs: the hypotheses a call returns, the plausibility
// score (bone lengths, the tree's pose density) and the options behind them.
#include "model/train.h"
#include "reconstruct/reconstruct.h"
#include "../common/synthetic_model.h"
#include "../common/test_camera.h"
#include "skeleton/synthetic.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace plcr {
namespace {

using test::SyntheticModel;

// The per-node probabilistic PCA written out plainly, node by node.
double BruteForceTreeNegLogDensity(const PoseModel& model, const PoseVector& pose) {
  double best = std::numeric_limits<double>::infinity();
  for (const NodeBlock& b : model.blocks) {
    const int skip = b.has_mean_column ? 1 : 0;
    const int k = static_cast<int>(b.bases.cols()) - skip;
    const Eigen::MatrixXd pcs = b.bases.rightCols(k);
    const Eigen::VectorXd var = b.variances.tail(k).cwiseMax(1e-12);
    const double explained = std::clamp(b.explained_variance, 1e-6, 1.0);
    const double total = var.sum() / explained;
    const double residual = std::max(total * (1 - explained) / std::max(1, kPoseDim - k), 1e-6 * total);
    const Eigen::VectorXd offset = pose - b.node_mean;
    const Eigen::VectorXd c = pcs.transpose() * offset;
    const double value = (c.array().square() / var.array()).sum() + (offset - pcs * c).squaredNorm() / residual +
                         var.array().log().sum() + (kPoseDim - k) * std::log(residual);
    best = std::min(best, value);
  }
  return best;
}

TEST(RunSelection, TreeDensityIsTheBestNodesProbabilisticPca) {
  const ReconstructionModel& model = SyntheticModel();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0, 1);
  std::vector<PoseVector> poses;
  for (const JointPositions& p : SyntheticMotion(SyntheticFamily::kPunch, 5, rng))
    poses.push_back(PrepareTrainingPose(model.model().skeleton, p));
  for (int node = 0; node < model.model().NumNodes(); node += 3) poses.push_back(model.model().blocks[node].node_mean);
  for (int i = 0; i < 5; ++i)
    poses.push_back(model.model().global_mean + 5 * PoseVector::NullaryExpr([&] { return normal(rng); }));
  for (const PoseVector& pose : poses) {
    const double expected = BruteForceTreeNegLogDensity(model.model(), pose);
    EXPECT_NEAR(model.TreeNegLogDensity(pose), expected, 1e-8 * std::max(1.0, std::abs(expected)));
  }
  // A node's own mean is more plausible than the same pose pushed far off.
  const PoseVector mean = model.model().blocks[1].node_mean;
  PoseVector off = mean;
  off.segment<3>(3 * kLWrist) += Eigen::Vector3d(40, -30, 25);
  EXPECT_LT(model.TreeNegLogDensity(mean), model.TreeNegLogDensity(off));
}

TEST(RunSelection, BoneLengthDeviationIsZeroForTheSkeletonAndTheScaleError) {
  const ReconstructionModel& model = SyntheticModel();
  std::mt19937_64 rng(8);
  for (const JointPositions& p : SyntheticMotion(SyntheticFamily::kJump, 4, rng)) {
    const JointPositions normalized = ToJointPositions(PrepareTrainingPose(model.model().skeleton, p));
    EXPECT_LT(model.BoneLengthDeviation(normalized), 1e-9);
    // Every bone 10% longer: a deviation of exactly 0.1.
    const JointPositions grown = (1.1 * normalized).colwise() + Eigen::Vector3d(3, -2, 7);
    EXPECT_NEAR(model.BoneLengthDeviation(grown), 0.1, 1e-9);
  }
}

Observation ProjectedPose(uint64_t seed) {
  std::mt19937_64 rng(seed);
  const JointPositions pose = SyntheticMotion(SyntheticFamily::kWalk, 3, rng).back();
  const WeakPerspectiveCamera camera = test::UprightCamera(0.2, 2.1, 1.9, Eigen::Vector2d(300, 200));
  Observation o;
  o.keypoints_in_image = camera.Project(pose);
  return o;
}

TEST(RunSelection, HypothesesAreEveryRunBestFirstAndTheResultIsTheFirst) {
  const ReconstructionModel& model = SyntheticModel();
  for (const std::string method : {"plcr_hybrid", "sparse_hybrid", "plcr_multi", "sparse_multi"}) {
    ReconstructOptions options;
    ASSERT_TRUE(ReconstructOptionsForMethod(method + ":hypotheses=100", &options)) << method;
    const Observation o = ProjectedPose(3);
    ReconstructResult result;
    ASSERT_TRUE(Reconstruct(options, model, o, &result)) << TerminationName(result.termination);
    // Two torso cameras; the anchored runs and the anchor-free starts of each.
    const int per_camera = options.method == ReconstructMethod::kPlcr ? options.anchor_candidates + options.free_starts
                                                                      : options.sparse_starts;
    ASSERT_EQ(static_cast<int>(result.hypotheses.size()), 2 * per_camera) << method;
    const PoseHypothesis& first = result.hypotheses.front();
    EXPECT_EQ(first.joints_in_model, result.joints_in_model) << method;
    EXPECT_EQ(first.camera.rotation, result.camera.rotation) << method;
    EXPECT_EQ(first.anchor_node, result.anchor_node) << method;
    int anchor_free = 0;
    for (size_t i = 0; i < result.hypotheses.size(); ++i) {
      const PoseHypothesis& h = result.hypotheses[i];
      if (i > 0) {
        EXPECT_LE(result.hypotheses[i - 1].score, h.score) << method;
      }
      anchor_free += h.anchor_node < 0 ? 1 : 0;
      // The score is what the options say it is.
      double expected = h.objective;
      if (options.run_selection == RunSelection::kPlausible)
        expected = std::log(std::max(h.objective, 1e-12)) +
                   options.bone_weight * std::log(std::max(model.BoneLengthDeviation(h.joints_in_model), 1e-9)) +
                   options.density_weight * model.TreeNegLogDensity(ToPoseVector(h.joints_in_model)) / kPoseDim;
      if (options.run_selection == RunSelection::kPlausible) {
        EXPECT_NEAR(h.score, expected, 1e-9 * std::abs(expected));
      }
      EXPECT_TRUE(h.joints_in_model.allFinite());
      EXPECT_GT(h.camera.scale, 0);
    }
    const int expected_free = options.method == ReconstructMethod::kPlcr ? 2 * options.free_starts : 2 * per_camera;
    EXPECT_EQ(anchor_free, expected_free) << method;
    // Fewer asked, fewer given: the same best ones.
    ReconstructOptions two = options;
    two.max_hypotheses = 2;
    ReconstructResult limited;
    ASSERT_TRUE(Reconstruct(two, model, o, &limited));
    ASSERT_EQ(limited.hypotheses.size(), 2u);
    EXPECT_EQ(limited.hypotheses[1].joints_in_model, result.hypotheses[1].joints_in_model);
    EXPECT_EQ(limited.joints_in_model, result.joints_in_model);
  }
}

TEST(RunSelection, ThePlausibleChoiceCanDifferFromTheLowestObjective) {
  // Over a few views, the plausible selection must at least once pick a run
  // other than the lowest objective (else the option would do nothing), and
  // with every weight at 0 it is the lowest objective again.
  const ReconstructionModel& model = SyntheticModel();
  ReconstructOptions plausible, objective_only, zero_weights;
  ASSERT_TRUE(ReconstructOptionsForMethod("plcr_hybrid:hypotheses=100", &plausible));
  objective_only = plausible;
  objective_only.run_selection = RunSelection::kObjective;
  zero_weights = plausible;
  zero_weights.bone_weight = 0;
  zero_weights.density_weight = 0;
  int differ = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const Observation o = ProjectedPose(seed);
    ReconstructResult a, b, c;
    ASSERT_TRUE(Reconstruct(plausible, model, o, &a));
    ASSERT_TRUE(Reconstruct(objective_only, model, o, &b));
    ASSERT_TRUE(Reconstruct(zero_weights, model, o, &c));
    EXPECT_EQ(c.joints_in_model, b.joints_in_model) << seed;
    differ += a.joints_in_model == b.joints_in_model ? 0 : 1;
  }
  EXPECT_GT(differ, 0);
}

TEST(RunSelection, OptionsParseAndCheck) {
  ReconstructOptions o;
  ASSERT_TRUE(ReconstructOptionsForMethod("plcr_multi:select=plausible:bone_w=2:density_w=0.5:hypotheses=3", &o));
  EXPECT_EQ(o.run_selection, RunSelection::kPlausible);
  EXPECT_EQ(o.bone_weight, 2);
  EXPECT_EQ(o.density_weight, 0.5);
  EXPECT_EQ(o.max_hypotheses, 3);
  ASSERT_TRUE(ReconstructOptionsForMethod("plcr_hybrid:select=objective", &o));
  EXPECT_EQ(o.run_selection, RunSelection::kObjective);
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr_hybrid:select=best", &o));
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr_hybrid:bone_w=-1", &o));
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr_hybrid:density_w=-0.1", &o));
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr_hybrid:hypotheses=-1", &o));
  ReconstructOptions d;
  ASSERT_TRUE(ReconstructOptionsForMethod("default", &d));
  ASSERT_TRUE(ReconstructOptionsForMethod(DefaultMethodName(), &o));
  EXPECT_EQ(d.run_selection, o.run_selection);
  EXPECT_EQ(d.free_starts, o.free_starts);
}

}  // namespace
}  // namespace plcr
