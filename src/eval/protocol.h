// The paper's evaluation protocol (Sec. 4) as plcr-spec.md fixes it:
// leave-one-subject-out rounds on the CMU main set (plus the climbing round),
// seeded random weak-perspective cameras, similarity-Procrustes errors,
// reconstruction rate at 0.3, 2D noise levels, anchor statistics.
#pragma once

#include "model/train.h"
#include "reconstruct/reconstruct.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace plcr {

struct EvalOptions {
  int stride = 4;      // every stride-th frame of the 120 fps data (4 = 30 fps)
  uint64_t seed = 1;   // cameras and noise
  // Methods (ReconstructOptionsForMethod names); empty = plcr_lambda_<v> for
  // every lambda, sparse, ramakrishna, the named variants and default.
  std::vector<std::string> methods;
  std::vector<double> lambdas = {0, 0.1, 0.2, 0.3};
  // Noise std as a share of the 2D bounding-box width (Table 3).
  std::vector<double> noise = {0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4};
  // Methods run at every noise level; empty = default, sparse_hybrid, ramakrishna.
  std::vector<std::string> noise_methods;
  int max_poses_per_round = 0;  // 0 = every test pose; else evenly spaced subset
  int threads = 0;              // 0 = all cores
  // Also report "<method>/oracle": per pose the best of the method's PMP runs
  // by the true 3D error, i.e. what a perfect choice among its runs would reach.
  bool oracle = false;
  double subject_height_px = 300;  // camera scale: the skeleton's standing height in pixels
  double threshold = 0.3;          // rec_rate threshold on the normalized max joint error
  TrainOptions train;              // how each round's model is trained

  bool Check(std::string* error) const;
  std::vector<std::string> EffectiveMethods() const;
  std::vector<std::string> EffectiveNoiseMethods() const;
};

inline const std::vector<std::string>& EvalCategories() {
  static const std::vector<std::string> c = {"walking", "running", "jumping", "boxing", "climbing"};
  return c;
}

struct EvalRound {
  std::string category;
  std::string subject;  // "" for the climbing round (all climbing)
  int train_poses = 0;
  int test_poses = 0;
  double train_seconds = 0;
};

// Sums over poses for one (method, round) or one (method, noise, round).
struct ErrorSums {
  double error_sum = 0;  // normalized max joint errors
  double mean_joint_sum = 0;
  int hits = 0;          // error < threshold
  int poses = 0;
  int failures = 0;      // frames Reconstruct refused (counted with the mean pose)
  void Add(double max_joint, double mean_joint, bool hit, bool failed) {
    error_sum += max_joint;
    mean_joint_sum += mean_joint;
    hits += hit ? 1 : 0;
    poses += 1;
    failures += failed ? 1 : 0;
  }
};

struct CategoryFigures {
  double rec_error = 0, rec_rate = 0, mpjpe = 0;
  int poses = 0, failures = 0;
};

struct EvalReport {
  EvalOptions options;
  std::vector<std::string> methods, noise_methods;
  std::vector<EvalRound> rounds;
  int test_poses = 0;
  // method -> round index -> sums
  std::map<std::string, std::vector<ErrorSums>> by_round;
  // method -> noise k (as text) -> round -> sums
  std::map<std::string, std::map<std::string, std::vector<ErrorSums>>> noise_by_round;
  std::map<std::string, std::array<double, kNumJoints>> per_joint_sum;  // method -> joint
  std::map<std::string, std::vector<double>> timing_us;                 // method -> per call
  std::string anchor_method;
  std::map<int, int> anchor_depth_count, node_path_distance_count;
  double total_seconds = 0;

  // Mean over the category's rounds (the paper), "all" = mean over categories,
  // "pooled" = over every test pose.
  CategoryFigures Figures(const std::string& method, const std::string& category) const;
  CategoryFigures NoiseFigures(const std::string& method, const std::string& k, const std::string& category) const;
};

using EvalProgress = std::function<void(const std::string&)>;

EvalReport RunEvaluation(const Dataset& dataset, const EvalOptions& options, const EvalProgress& progress = nullptr);

std::string FormatMarkdown(const EvalReport& report);
nlohmann::json ToJson(const EvalReport& report);

// Ankle-to-head_top height of the skeleton's mean bone lengths (cm): the
// protocol's camera scale is subject_height_px / StandingHeight.
double StandingHeight(const SkeletonNormalizer& skeleton);

// The camera of the protocol for test pose `index` of round `round`.
WeakPerspectiveCamera ProtocolCamera(uint64_t seed, int round, int index, double scale);

// The test pose's own path in the tree, by nearest subspace from the root down.
std::vector<int> NearestSubspacePath(const PoseModel& model, const PoseVector& pose_in_model);

}  // namespace plcr
