// The paper's evaluation protocol (Sec. 4) as plcr-spec.md fixes it:
// leave-one-subject-out rounds on the CMU main set (plus the climbing round),
// seeded random weak-perspective cameras, similarity-Procrustes errors,
// reconstruction rate at 0.3, 2D noise levels, anchor statistics; and the same
// measurements on other splits: leave-one-subject-out over any test set with
// any training sets ("loso"), and train on some sets, test on another ("cross").
#pragma once

#include "io/dataset.h"
#include "model/train.h"
#include "reconstruct/reconstruct.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace plcr {

struct EvalOptions {
  // "paper": the paper's rounds on the CMU main set (its five categories);
  // "loso": one round per subject of the test set, training on every trial of
  //   the training sets that is not that subject's; a test category with a single
  //   subject is held out instead in `folds` folds of its trials;
  // "cross": one round, training on the training sets, testing on the test set;
  // "sequence": loso's rounds, the test trials as clips (RunSequenceEvaluation).
  std::string protocol = "paper";
  int folds = 4;
  double pose_rate = 30;  // poses per second of motion read from every file (4 = every 4th of 120 fps)
  int stride = 0;         // > 0: every stride-th frame of every file instead
  uint64_t seed = 1;      // cameras and noise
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
  // Also report "skeleton_floor": the truth itself brought to the model's
  // skeleton (bone lengths, rigid shapes), i.e. the error a perfect pose of the
  // model's body still makes on another body.
  bool skeleton_floor = false;
  // Diagnostic: test every pose on the model's body instead of its own (what
  // the error would be if the person had the training skeleton's proportions).
  bool test_at_model_skeleton = false;
  double subject_height_px = 300;  // camera scale: the skeleton's standing height in pixels
  double threshold = 0.3;          // rec_rate threshold on the normalized max joint error
  TrainOptions train;              // how each round's model is trained
  // Shard shard_index of shard_count: only the rounds r with r % shard_count ==
  // shard_index are run (eval/shard.h merges the shards' JSON).
  int shard_index = 0;
  int shard_count = 1;
  // "sequence" (eval/sequence.h; loso's rounds): clips of clip_frames
  // consecutive poses (at the data's pose rate), clips_per_trial per test trial.
  int clip_frames = 150;
  int clips_per_trial = 1;

  bool Check(std::string* error) const;
  std::vector<std::string> EffectiveMethods() const;
  std::vector<std::string> EffectiveNoiseMethods() const;
};

inline const std::vector<std::string>& EvalCategories() {
  static const std::vector<std::string> c = {"walking", "running", "jumping", "boxing", "climbing"};
  return c;
}

struct EvalRound {
  std::string category;  // paper and fold rounds: the category tested; "" when the round tests several
  std::string subject;   // "" for the climbing round (all climbing), fold and cross rounds
  std::string name;      // "walking 02", "S1", "dance fold 2/4", "cross"
  int index = 0;         // its place among the protocol's rounds (also in a shard)
  int train_poses = 0;
  int test_poses = 0;
  double train_seconds = 0;
};

// Sums over poses for one (method, round) or one (method, noise, round).
struct ErrorSums {
  double error_sum = 0;  // normalized max joint errors
  double mean_joint_sum = 0;
  double pa_mpjpe_sum = 0;  // cm, over the 17 Human3.6M-style joints
  int hits = 0;             // error < threshold
  int poses = 0;
  int failures = 0;  // frames Reconstruct refused (counted with the mean pose)
  void Add(double max_joint, double mean_joint, double pa_mpjpe, bool hit, bool failed) {
    error_sum += max_joint;
    mean_joint_sum += mean_joint;
    pa_mpjpe_sum += pa_mpjpe;
    hits += hit ? 1 : 0;
    poses += 1;
    failures += failed ? 1 : 0;
  }
  // Adds another's sums (a chunk's, a shard's) to these.
  void Add(const ErrorSums& other) {
    error_sum += other.error_sum;
    mean_joint_sum += other.mean_joint_sum;
    pa_mpjpe_sum += other.pa_mpjpe_sum;
    hits += other.hits;
    poses += other.poses;
    failures += other.failures;
  }
};

struct CategoryFigures {
  double rec_error = 0, rec_rate = 0, mpjpe = 0;
  double pa_mpjpe_mm = 0;  // PA-MPJPE over the 17 Human3.6M-style joints, mm
  int poses = 0, failures = 0;
};

struct EvalReport {
  EvalOptions options;
  std::vector<std::string> methods, noise_methods;
  std::vector<EvalRound> rounds;
  int planned_rounds = 0;  // rounds of the protocol (rounds has fewer in a shard)
  // The table's rows: the paper's five, or the test set's categories.
  std::vector<std::string> categories;
  // A cell is the test poses of one category in one round (the paper's rounds
  // have one category each, so there cells and rounds are the same).
  struct Cell {
    int round = 0;
    std::string category;
  };
  std::vector<Cell> cells;
  int test_poses = 0;
  // method -> cell index -> sums
  std::map<std::string, std::vector<ErrorSums>> by_round;
  // method -> noise k (as text) -> cell -> sums
  std::map<std::string, std::map<std::string, std::vector<ErrorSums>>> noise_by_round;
  std::map<std::string, std::array<double, kNumJoints>> per_joint_sum;  // method -> joint
  std::map<std::string, std::vector<double>> timing_us;                 // method -> per call
  std::string anchor_method;
  std::map<int, int> anchor_depth_count, node_path_distance_count;
  double total_seconds = 0;

  // Mean over the category's cells (the paper: its rounds), "all" = mean over
  // categories, "pooled" = over every test pose.
  CategoryFigures Figures(const std::string& method, const std::string& category) const;
  CategoryFigures NoiseFigures(const std::string& method, const std::string& k, const std::string& category) const;
};

using EvalProgress = std::function<void(const std::string&)>;

// The paper's protocol reads its test poses from `train` (pass the same set as
// `test`); loso and cross test on `test`.
EvalReport RunEvaluation(const Dataset& train, const Dataset& test, const EvalOptions& options,
                         const EvalProgress& progress = nullptr);
inline EvalReport RunEvaluation(const Dataset& dataset, const EvalOptions& options,
                                const EvalProgress& progress = nullptr) {
  return RunEvaluation(dataset, dataset, options, progress);
}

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
