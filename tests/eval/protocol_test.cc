// The paper's protocol: its cameras, the nearest-subspace path, a whole (tiny,
// synthetic) RunEvaluation and its Markdown and JSON reports.
#include "eval/protocol.h"
#include "skeleton/synthetic.h"
#include "../common/synthetic_model.h"
#include "../common/synthetic_eval.h"

#include <numbers>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <random>
#include <vector>

namespace plcr {
namespace {

TEST(Protocol, CamerasAreSeededOrthonormalAndLookAtTheSubject) {
  const WeakPerspectiveCamera a = ProtocolCamera(1, 2, 3, 1.9), b = ProtocolCamera(1, 2, 3, 1.9);
  EXPECT_EQ(a.rotation, b.rotation);
  EXPECT_EQ(a.translation, b.translation);
  EXPECT_NE(ProtocolCamera(2, 2, 3, 1.9).rotation, a.rotation);
  double elevation_sum = 0;
  for (int i = 0; i < 2000; ++i) {
    const WeakPerspectiveCamera c = ProtocolCamera(7, 0, i, 1.9);
    EXPECT_LT((c.rotation * c.rotation.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(c.rotation.determinant(), 1.0, 1e-12);
    // World up projects upwards in the image (image y grows down) unless the camera is far above.
    const Eigen::Vector2d up = c.Projection() * Eigen::Vector3d::UnitY();
    EXPECT_LT(up.y(), 0.0);
    elevation_sum += std::asin(-c.rotation(2, 1)) * 180 / std::numbers::pi;  // forward . up = -sin(elevation)
  }
  EXPECT_NEAR(elevation_sum / 2000, 10.0, 1.0);  // N(10, 10) degrees
}

TEST(Protocol, NearestSubspacePathEndsInALeaf) {
  const test::SyntheticSet set = test::SyntheticTrainingSet({SyntheticFamily::kWalk, SyntheticFamily::kPunch}, 150, 3);
  const std::vector<JointPositions>& poses = set.poses;
  TrainSummary summary;
  const PoseModel model = test::TrainSyntheticModel(set, 3, &summary, /*with_categories=*/false);
  int same_leaf = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::vector<int> path = NearestSubspacePath(model, PrepareTrainingPose(model.skeleton, poses[i]));
    EXPECT_TRUE(model.nodes[path.back()].children.empty());
    EXPECT_EQ(path.front(), 0);
    same_leaf += path.back() == summary.leaf_of_pose[i];
  }
  // Nearest subspace mostly agrees with the clustering that built the tree.
  EXPECT_GT(same_leaf, static_cast<int>(poses.size() / 2));
}

TEST(RunEvaluation, TinySyntheticLeaveOneSubjectOut) {
  const Dataset dataset = test::SyntheticEvalSet();
  const EvalOptions options = test::SmallEvalOptions();
  std::string why;
  ASSERT_TRUE(options.Check(&why)) << why;
  const EvalReport report = RunEvaluation(dataset, options);
  ASSERT_EQ(report.rounds.size(), 3u);
  int test_poses = 0;
  for (const EvalRound& round : report.rounds) {
    EXPECT_GT(round.train_poses, 0) << round.name;
    EXPECT_GT(round.test_poses, 0) << round.name;
    EXPECT_LE(round.test_poses, options.max_poses_per_round) << round.name;
    test_poses += round.test_poses;
  }
  EXPECT_EQ(report.test_poses, test_poses);
  EXPECT_EQ(report.methods, options.methods);
  std::map<std::string, double> pooled_error;
  for (const std::string& m : report.methods) {
    const CategoryFigures pooled = report.Figures(m, "pooled");
    pooled_error[m] = pooled.rec_error;
    EXPECT_EQ(pooled.poses, test_poses) << m;
    EXPECT_TRUE(std::isfinite(pooled.rec_error)) << m;
    EXPECT_GE(pooled.rec_rate, 0.0) << m;
    EXPECT_LE(pooled.rec_rate, 1.0) << m;
    for (const std::string c : {"walking", "jumping", "boxing"})
      EXPECT_GT(report.Figures(m, c).poses, 0) << m << " " << c;
  }
  // The same seed gives the same figures (on one thread: with more, the sums of
  // the blocks of poses are added in the order they finish).
  EvalOptions one_thread = options;
  one_thread.threads = 1;
  const EvalReport first = RunEvaluation(dataset, one_thread), again = RunEvaluation(dataset, one_thread);
  for (const std::string& m : report.methods) {
    EXPECT_EQ(ToJson(first)["methods"][m], ToJson(again)["methods"][m]) << m;
    EXPECT_NEAR(first.Figures(m, "pooled").rec_error, pooled_error[m], 1e-9) << m;
  }
}

TEST(EvalReports, MarkdownAndJsonOfATinyRun) {
  const EvalReport report = RunEvaluation(test::SyntheticEvalSet(), test::SmallEvalOptions());
  const std::string md = FormatMarkdown(report);
  for (const std::string part : {"| default |", "| sparse |", "walking", "jumping", "boxing", "Table 5: anchor depth",
                                 "Fig. 3a: mean normalized error per joint", "| l_ankle |", "Eval wall time"})
    EXPECT_NE(md.find(part), std::string::npos) << "missing '" << part << "' in:\n" << md;

  const nlohmann::json j = ToJson(report);
  EXPECT_EQ(j["protocol"]["name"], "loso");
  EXPECT_EQ(j["protocol"]["rounds"].size(), 3u);
  EXPECT_EQ(j["protocol"]["test_poses"], report.test_poses);
  EXPECT_EQ(j["methods"]["default"]["pooled"]["poses"], report.test_poses);
  EXPECT_DOUBLE_EQ(j["methods"]["sparse"]["all"]["rec_error"].get<double>(), report.Figures("sparse", "all").rec_error);
  EXPECT_EQ(j["rounds"]["default"].size(), report.cells.size());
  EXPECT_EQ(j["per_joint"]["default"].size(), static_cast<size_t>(kNumJoints));
  EXPECT_TRUE(j["noise"]["sparse"].contains("0.05"));
  EXPECT_TRUE(j["timing"]["default"].contains("median_us"));
  // The JSON text parses back to the same document.
  EXPECT_EQ(nlohmann::json::parse(j.dump()), j);
}

}  // namespace
}  // namespace plcr
