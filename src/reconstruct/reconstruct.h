// 3D pose and camera from the 2D joints of one frame (paper Sec. 3.3-3.4):
// anchor search in the pose tree, then projected matching pursuit (PMP) with
// the locality adaptor (Eq. 5). Also the baselines: `sparse` (the same
// dictionary without locality) and `ramakrishna` (per-action-class PCA
// dictionary, largest-projection selection, limb-length constraint).
// Thread safe: a ReconstructionModel is read-only; every call has its own scratch.
#pragma once

#include "model/pose_model.h"
#include "reconstruct/body.h"
#include "reconstruct/camera.h"
#include "reconstruct/detector_mapping.h"

#include <Eigen/Core>

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace plcr {

enum class ReconstructMethod { kPlcr, kSparse, kRamakrishna };
enum class AnchorSearch { kTopDown, kAllNodes };
enum class AnchorScore { kReprojection, kMarginalLikelihood };
// How the result is chosen among the PMP runs (anchors, starts, cameras).
enum class RunSelection {
  kObjective,  // the lowest final objective (reprojection + prior): the paper's single run generalized
  // The lowest log(objective / |2D|^2) + bone_weight log(BoneLengthDeviation)
  // + density_weight TreeNegLogDensity / 54: the 2D fit and the 3D pose's
  // plausibility (its bone lengths, and how near it lies to a node's pose distribution).
  kPlausible,
};

struct ReconstructOptions {
  ReconstructMethod method = ReconstructMethod::kPlcr;
  int max_bases = 10;             // E: sparsity
  double locality_weight = 0.2;   // lambda of Eq. 5
  double locality_sigma = 1.0;    // sigma of the locality adaptor
  int locality_max_distance = 2;  // d_M (tree edges); bases farther from the anchor are never picked
  // Adaptive locality: at each step the penalty is scaled by exp(-widen r),
  // r the relative residual (|2D residual| / |2D pose|): weaker while the fit
  // is poor. 0 = the paper's fixed penalty.
  double locality_widen = 0.0;
  // Stop adding bases when the RMS reprojection error, relative to the 2D
  // pose's RMS radius, falls below this (tau).
  double tolerance = 1e-3;
  int inner_iterations = 10;      // camera / coefficient alternations per added basis
  double inner_tolerance = 1e-4;  // ...until the 2D change (relative RMS) is below this
  AnchorSearch anchor_search = AnchorSearch::kTopDown;
  AnchorScore anchor_score = AnchorScore::kReprojection;
  // Run PMP around the best `anchor_candidates` anchors and keep the lowest
  // final objective (1 = the paper: the single best anchor).
  int anchor_candidates = 1;
  // Before picking the anchor_candidates: rescore the best anchor_refine_nodes
  // nodes after anchor_refine alternations of the node's block fit and the
  // camera fit (0 = score at the initial camera only, the paper).
  int anchor_refine = 0;
  // Pick the anchors over all initial cameras together (the best
  // anchor_candidates x cameras (camera, anchor) pairs) instead of per camera.
  bool joint_anchors = false;
  int anchor_refine_nodes = 15;
  // The anchor-free methods' equal-compute control: run PMP sparse_starts
  // times, run s beginning with the s-th best first basis; keep the lowest objective.
  int sparse_starts = 1;
  // plcr: also run PMP without locality this many times (as sparse_starts)
  // per camera, competing with the anchored runs on the final objective.
  int free_starts = 0;
  // Gaussian prior on the coefficients, beta: beta s0^2 sum_j w_j^2 / var_j
  // (s0 = the initial camera's scale); 0 = none (the paper).
  double prior_weight = 0.0;
  // Noise-aware number of bases: after the greedy selection a run keeps its
  // first k bases (k <= E) minimizing objective_k + basis_penalty k s^2,
  // s^2 = the objective with all E bases per remaining degree of freedom (the
  // 2D noise the fit cannot explain; Mallows' Cp at 2), and that penalty
  // counts in its final objective. 0 = all the bases the selection made.
  double basis_penalty = 0.0;
  bool two_candidate_camera = false;  // run from both torso-plane cameras, keep the better fit
  bool freeze_scale = true;           // keep the initial camera's scale (else refit it)
  bool refine_camera = true;          // false: keep the initial (e.g. a known) camera throughout
  bool limb_constraint = false;       // sum of squared bone lengths = the skeleton's
  int min_observed_joints = 5;
  RunSelection run_selection = RunSelection::kObjective;
  double bone_weight = 1.0;     // kPlausible: weight of the log bone-length deviation
  double density_weight = 0.8;  // kPlausible: weight of the tree's negative log density per pose coordinate
  // Also return the best max_hypotheses PMP runs (the result's own first) in
  // ReconstructResult::hypotheses: the other readings of an ambiguous frame.
  int max_hypotheses = 0;
  // The person's own body (body.h): after a reconstruction, fit the body
  // groups' bone scales to the 2D joints, move the joints to what the model's
  // body would show and reconstruct again, body_passes times; the result gets
  // the fitted proportions. 0 = the model's body.
  int body_passes = 0;
  BodyFitOptions body;
  // Where the detector's keypoints sit relative to the model's joints
  // (detector_mapping.h): with offsets, a first pass gives the camera, the
  // observation is moved to the model's joints, and a second pass, warm
  // started from the first, gives the result (its reprojection error is then
  // against the detector's points through the mapping). None: one pass.
  std::optional<KeypointOffsets> keypoint_offsets;
  // With a warm start (the previous frame of a track, WarmStart): the warm
  // search starts from the previous camera only (with this frame's scale),
  // with warm_anchor_candidates anchors near the previous anchor and
  // warm_free_starts anchor-free runs (0 / -1 = as anchor_candidates /
  // free_starts); with keypoint_offsets, the previous camera moves the
  // detector's points, so the warm search is one pass. When the warm result's
  // score is higher than the previous frame's by more than warm_fallback, the
  // cold search runs too and the lower score wins (infinity: never).
  int warm_anchor_candidates = 0;
  int warm_free_starts = -1;
  // The warm search also runs from the frame's torso camera whose rotation is
  // farthest from the previous one (the other reading of a mirror ambiguity,
  // two_candidate_camera), with this many anchors (over all nodes) and
  // anchor-free runs; 0 and 0 = the previous camera only.
  int warm_other_anchors = 0;
  int warm_other_free = 0;
  bool warm_both_torso_cameras = false;  // both torso cameras instead of the farthest
  double warm_fallback = std::numeric_limits<double>::infinity();
  // Run a frame's PMP runs in parallel (in the caller's TBB arena); the result
  // is the same as without. For callers that reconstruct one frame at a time
  // (the video's warm start, plcr lift of one frame); not a method parameter.
  bool parallel_runs = false;

  bool Check(std::string* error) const;
};

// Named method presets ("plcr", "sparse", "ramakrishna", "plcr_prior", ...),
// optionally followed by overrides "name:key=value:key=value" (keys: E,
// lambda, sigma, dM, widen, tau, inner, inner_tol, beta, cp, cams, freeze_scale, limb,
// min_joints, anchors, starts, free, refine, refine_nodes, joint,
// anchor=topdown|all, score=reprojection|ml, select=objective|plausible,
// bone_w, density_w, hypotheses, body, body_prior, warm_anchors, warm_free, warm_fallback,
// warm_other_anchors, warm_other_free, warm_both; the list is MethodOverrideKeys() of
// methods.h, the one table the parser is made from). Returns false for an unknown name or key,
// a value of the wrong kind (integer keys take whole numbers: E=2.7 is refused), or options
// that fail Check(); *error (when given) then says which and why.
bool ReconstructOptionsForMethod(const std::string& name, ReconstructOptions* options, std::string* error = nullptr);
std::vector<std::string> KnownMethodNames();
// The product's default method name.
std::string DefaultMethodName();

// Warm start from the previous frame of a track: its camera's rotation and
// translation (the scale is refitted per frame unless refine_camera is false)
// and the anchor search restricted to nodes within d_M of its anchor; its
// score bounds the warm search (ReconstructOptions::warm_fallback).
struct WarmStart {
  int anchor_node = -1;
  WeakPerspectiveCamera camera;
  double score = std::numeric_limits<double>::quiet_NaN();  // the previous ReconstructResult::score; NaN = no bound
};

// How a frame was searched.
enum class SearchKind {
  kCold,          // from the torso cameras, every anchor
  kWarm,          // from the previous frame's camera and near its anchor
  kWarmThenCold,  // the warm search, then the cold one (warm_fallback); the lower score won
};

// How a reconstruction ended.
enum class Termination {
  kNone,              // "none": not run
  kTolerance,         // "tolerance": the 2D fit reached tau (success)
  kMaxBases,          // "max_bases": E bases selected (success)
  kNoMoreBases,       // "no_more_bases": no basis left to add (success)
  kTooFewJoints,      // "too_few_joints": fewer observed joints than min_observed_joints
  kNonFiniteInput,    // "non_finite_input": a NaN or infinite coordinate or weight
  kDegeneratePoints,  // "degenerate_points": the joints do not span a plane, or the result is not finite
  kNoCamera,          // "no_camera": no initial camera could be fitted
};
// The text of the CSV's status column and of the messages.
const char* TerminationName(Termination termination);

// One PMP run's reading of the frame (ReconstructOptions::max_hypotheses).
struct PoseHypothesis {
  JointPositions joints_in_model = JointPositions::Zero();
  WeakPerspectiveCamera camera;
  double objective = 0;       // the final objective (reprojection + prior), relative to the 2D pose's squared norm
  double score = 0;           // what the runs were ranked by (options.run_selection), lower is better
  double relative_error = 0;  // as ReconstructResult::relative_error
  int anchor_node = -1;       // -1 for an anchor-free run
  int camera_candidate = 0;
  // The run's place among the runs from its camera: anchors best score
  // first, then the anchor-free starts (s-th best first basis).
  int run = 0;
};

struct ReconstructResult {
  bool success = false;
  // Why the run stopped (success) or the frame failed; TerminationName() for the text.
  Termination termination = Termination::kNone;
  JointPositions joints_in_model = JointPositions::Zero();  // NaN when !success
  WeakPerspectiveCamera camera;
  std::vector<int> selected_bases;  // indices into the dictionary used
  std::vector<int> selected_nodes;  // tree node (or category index) of each
  Eigen::VectorXd coefficients;
  int anchor_node = -1;
  int anchor_depth = -1;
  std::vector<int> anchor_path;  // nodes examined top-down (the path), root first
  double reprojection_rmse = std::numeric_limits<double>::quiet_NaN();  // pixels, over observed joints
  double relative_error = std::numeric_limits<double>::quiet_NaN();     // rmse / 2D RMS radius
  int iterations = 0;                                                   // inner iterations in all
  int camera_candidate = 0;                                             // which initial camera won
  std::vector<PoseHypothesis> hypotheses;     // best first; empty unless options.max_hypotheses > 0
  BodyScales body_scales = UnitBodyScales();  // per body group; all 1 unless options.body_passes > 0
  // The winning run's score (options.run_selection; lower is better): a
  // WarmStart's bound for the next frame.
  double score = std::numeric_limits<double>::quiet_NaN();
  SearchKind search = SearchKind::kCold;
  int pmp_runs = 0;  // PMP runs made for this result, over all passes and searches (the work done)
};

// A dictionary: bases as columns, with the node (or category) of each.
struct Dictionary {
  Eigen::MatrixXd bases;            // 54 x D
  Eigen::VectorXd variances;        // D
  std::vector<int> group_of_basis;  // node or category of each basis
  std::vector<int> group_begin;     // per group: first basis; group_begin[g+1] the end
  int NumGroups() const { return static_cast<int>(group_begin.size()) - 1; }
  Eigen::Map<const PoseVector> Basis(int j) const {
    return Eigen::Map<const PoseVector>(bases.data() + static_cast<Eigen::Index>(kPoseDim) * j);
  }
};

// A model prepared for reconstruction (read-only, share it between threads).
class ReconstructionModel {
 public:
  explicit ReconstructionModel(PoseModel model);
  const PoseModel& model() const { return model_; }
  const Dictionary& tree_dictionary() const { return tree_; }
  const Dictionary& category_dictionary() const { return categories_; }
  int NodeDistance(int a, int b) const { return distance_[a * model_.NumNodes() + b]; }
  double sum_squared_bone_length() const { return sum_squared_bone_length_; }
  // -2 log density (+ const) of a model-frame pose under the tree read as a
  // set of probabilistic PCA models, one per node (its mean, principal
  // components and their variances, the unexplained variance spread evenly
  // over the other directions): the minimum over the nodes.
  double TreeNegLogDensity(const PoseVector& pose_in_model) const;
  // sqrt(sum over bones (|bone| - mean length)^2 / sum of mean lengths^2):
  // 0 for a pose with the skeleton's bone lengths.
  double BoneLengthDeviation(const JointPositions& joints_in_model) const;

 private:
  // The nodes' probabilistic PCA, stacked: every node's components as
  // columns of one matrix, so one product gives every node's coordinates.
  Eigen::MatrixXd density_components_;                                     // 54 x (sum of k)
  Eigen::VectorXd density_inverse_variances_;                              // per column
  Eigen::VectorXd density_component_of_mean_;                              // per column: component . node mean
  Eigen::MatrixXd density_means_;                                          // 54 x nodes
  Eigen::VectorXd density_mean_norm2_;                                     // per node |mean|^2
  std::vector<int> density_begin_;                                         // per node: first column; [nodes] = the end
  std::vector<double> density_inverse_residual_, density_log_normalizer_;  // per node
  PoseModel model_;
  Dictionary tree_;
  Dictionary categories_;
  std::vector<int> distance_;
  double sum_squared_bone_length_ = 0;
};

// Returns result->success. A frame that cannot be reconstructed is not an
// exception: result->termination says why and the pose is NaN.
bool Reconstruct(const ReconstructOptions& options, const ReconstructionModel& model, const Observation& observation,
                 ReconstructResult* result, const WarmStart* warm_start = nullptr);

}  // namespace plcr
