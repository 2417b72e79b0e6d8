#include "reconstruct/reconstruct.h"

#include "internal/pmp_solver.h"
#include "util/error.h"
#include "util/parallel.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace plcr {
namespace {

using namespace pmp;

void Fail(ReconstructResult* result, Termination why) {
  *result = ReconstructResult{};
  result->success = false;
  result->termination = why;
  result->joints_in_model.setConstant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace

namespace {

// A PMP run to make: per camera, around one of the best anchors (plcr) or
// from the s-th best first basis (the anchor-free methods, and plcr's free_starts).
struct Task {
  size_t camera_index;
  int anchor;  // -1 - s: anchor-free, starting from the s-th best first basis
  WeakPerspectiveCamera start;
  std::vector<int> path;
  double score = 0;  // the anchor's score (joint pooling)
};

// The observed joints (weight > 0) into frame->joints and their extent
// (*low, *high); false when one of them is not finite.
bool CollectObservedJoints(const Observation& input, Frame* frame, Eigen::Vector2d* low, Eigen::Vector2d* high) {
  *low = Eigen::Vector2d::Constant(kInf);
  *high = Eigen::Vector2d::Constant(-kInf);
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = input.weights[l];
    if (!(w > 0)) continue;
    if (!std::isfinite(w) || !input.keypoints_in_image.col(l).allFinite()) return false;
    frame->joints.push_back(l);
    *low = low->cwiseMin(input.keypoints_in_image.col(l));
    *high = high->cwiseMax(input.keypoints_in_image.col(l));
  }
  return true;
}

// Pixels are an arbitrary unit: solve with the observed extent near 256 by
// a power of two (which scales exactly), and scale the camera back at the
// end. The thresholds inside are then scale-free, and huge coordinates
// cannot overflow.
double SolvingUnit(const Frame& frame, const Eigen::Vector2d& low, const Eigen::Vector2d& high) {
  double unit = 1;
  if (!frame.joints.empty() && (high - low).maxCoeff() > 0)
    unit = std::exp2(std::clamp(std::round(std::log2((high - low).maxCoeff() / 256)), -1000.0, 1000.0));
  return unit;
}

// The frame's sqrt weights, its weighted-centred sqrt-weighted target and
// the mean pose's observed joints centred the same way.
void WeightTarget(const Observation& observation, const PoseVector& global_mean, Frame* frame) {
  const int n = static_cast<int>(frame->joints.size());
  frame->sqrt_weight.resize(n);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) {
    const double w = observation.weights[frame->joints[i]];
    frame->sqrt_weight[i] = std::sqrt(w);
    frame->total_weight += w;
    mean += w * observation.keypoints_in_image.col(frame->joints[i]);
  }
  mean /= frame->total_weight;
  frame->target.resize(2 * n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = observation.keypoints_in_image.col(frame->joints[i]) - mean;
    frame->target[2 * i] = frame->sqrt_weight[i] * p.x();
    frame->target[2 * i + 1] = frame->sqrt_weight[i] * p.y();
  }
  frame->target_norm = frame->target.norm();
  frame->centred_mean = CentredJoints(*frame, global_mean);
}

// Points that do not span a plane cannot fix a camera: the termination, or
// nothing when they do.
std::optional<Termination> CheckSpansPlane(const Frame& frame) {
  const int n = static_cast<int>(frame.joints.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d t(frame.target[2 * i], frame.target[2 * i + 1]);
    scatter += t * t.transpose();
  }
  const double trace = scatter.trace();
  if (!std::isfinite(trace)) return Termination::kNonFiniteInput;  // finite coordinates whose squares overflow
  if (!(trace > 0) || !(scatter.determinant() > 1e-10 * trace * trace)) return Termination::kDegeneratePoints;
  return std::nullopt;
}

// Initial camera(s): fitted to the mean pose on the torso (Algorithm 1, step 2).
std::vector<WeakPerspectiveCamera> TorsoCameras(const ReconstructOptions& options, const JointPositions& mean_joints,
                                                const Observation& observation) {
  std::vector<WeakPerspectiveCamera> cameras;
  std::array<WeakPerspectiveCamera, 2> candidates;
  const int count =
      options.two_candidate_camera ? PlanarCameraCandidates(mean_joints, observation, TorsoJoints(), &candidates) : 0;
  for (int k = 0; k < count; ++k) cameras.push_back(candidates[k]);
  if (cameras.empty()) {
    Observation torso = observation;
    torso.weights.setZero();
    for (int j : TorsoJoints()) torso.weights[j] = observation.weights[j];
    WeakPerspectiveCamera camera;
    if (FitCamera(mean_joints, torso, &camera) || FitCamera(mean_joints, observation, &camera))
      cameras.push_back(camera);
  }
  return cameras;
}

// With a warm start: the previous frame's camera first, then the other
// readings (warm_other_*) from the torso cameras.
void PutWarmCameraFirst(const ReconstructOptions& options, const WarmStart& warm_start,
                        std::vector<WeakPerspectiveCamera>* cameras) {
  // The previous frame's rotation and translation, but the scale of this
  // frame's torso fit: a scale carried from frame to frame drifts (the pose
  // grows as the scale shrinks) and nothing would pull it back. A camera
  // that is not refined (a known camera) is kept as given.
  WeakPerspectiveCamera warm = warm_start.camera;
  if (!cameras->empty() && options.refine_camera) warm.scale = cameras->front().scale;
  // The other reading: the torso camera farthest from the previous rotation.
  std::vector<WeakPerspectiveCamera> others;
  if (options.warm_other_anchors + options.warm_other_free > 0 && cameras->size() == 2) {
    auto angle = [&](const WeakPerspectiveCamera& c) { return (c.rotation.transpose() * warm.rotation).trace(); };
    if (options.warm_both_torso_cameras)
      others = *cameras;
    else
      others.push_back(angle((*cameras)[0]) < angle((*cameras)[1]) ? (*cameras)[0] : (*cameras)[1]);
  }
  cameras->assign(1, warm);
  cameras->insert(cameras->end(), others.begin(), others.end());
}

double PriorScale2(const ReconstructOptions& options, const WeakPerspectiveCamera& camera) {
  return options.prior_weight * camera.scale * camera.scale;
}

// Camera k's tasks, appended to *tasks: the anchor-free starts, or (plcr)
// the best anchors (rescored at their own cameras with anchor_refine) and
// the free starts competing with them on the objective. `other`: camera k
// is another reading of a warm start (warm_other_*).
void AddCameraTasks(const ReconstructOptions& options, const ReconstructionModel& model, const Frame& frame,
                    const std::vector<WeakPerspectiveCamera>& cameras, size_t k, bool other,
                    const WarmStart* warm_start, const Solver& solver, std::vector<Task>* tasks) {
  if (options.method != ReconstructMethod::kPlcr) {
    const int starts = other ? std::max(1, options.warm_other_free) : options.sparse_starts;
    for (int start = 0; start < starts; ++start) tasks->push_back({k, -1 - start, cameras[k], {}});
    return;
  }
  const int anchor_candidates = other ? options.warm_other_anchors : options.anchor_candidates;
  const int free_starts = other ? options.warm_other_free : options.free_starts;
  const Eigen::Matrix<double, 2, 3> m = cameras[k].Projection();
  const TargetVector y = frame.target - ProjectCentred(frame, m, model.model().global_mean);
  std::vector<int> path;
  const auto scored = anchor_candidates > 0 ? solver.ScoreAnchors(m, y, other ? nullptr : warm_start, &path)
                                            : std::vector<std::pair<double, int>>{};
  std::vector<Task> anchored;
  if (options.anchor_refine > 0 && options.refine_camera) {
    // Rescore the best nodes, each at a camera fitted to its own block,
    // and start each anchor's PMP from its camera.
    const size_t count = std::min(scored.size(), static_cast<size_t>(options.anchor_refine_nodes));
    for (size_t a = 0; a < count; ++a) {
      WeakPerspectiveCamera camera = cameras[k];
      const double score = solver.RefinedNodeScore(scored[a].second, options.anchor_refine, &camera);
      anchored.push_back({k, scored[a].second, camera, {}, std::isfinite(score) ? score : kInf});
    }
    std::stable_sort(anchored.begin(), anchored.end(), [](const Task& a, const Task& b) { return a.score < b.score; });
  } else {
    for (const auto& [score, node] : scored) anchored.push_back({k, node, cameras[k], {}, score});
  }
  // Joint pooling keeps every scored anchor for the ranking below.
  if (!options.joint_anchors && static_cast<int>(anchored.size()) > anchor_candidates)
    anchored.resize(anchor_candidates);
  for (size_t a = 0; a < anchored.size(); ++a)
    anchored[a].path = a == 0 && options.anchor_refine == 0 ? path : model.model().PathFromRoot(anchored[a].anchor);
  tasks->insert(tasks->end(), anchored.begin(), anchored.end());
  // Anchor-free runs competing with the anchored ones on the objective.
  for (int start = 0; start < free_starts; ++start) tasks->push_back({k, -1 - start, cameras[k], {}, -kInf});
}

// Every camera's tasks; with joint pooling (plcr), the best anchor_candidates
// x (number of cameras) (camera, anchor) pairs over all cameras (the scores
// of both torso cameras share a scale).
std::vector<Task> PlanTasks(const ReconstructOptions& options, const ReconstructionModel& model, const Frame& frame,
                            const std::vector<WeakPerspectiveCamera>& cameras, const WarmStart* warm_start,
                            Solver* solver) {
  std::vector<Task> tasks;
  for (size_t k = 0; k < cameras.size(); ++k) {
    solver->prior_scale2 = PriorScale2(options, cameras[k]);
    // With a warm start, cameras 1 (and 2) are the other readings (warm_other_*).
    const bool other = warm_start && k >= 1;
    AddCameraTasks(options, model, frame, cameras, k, other, warm_start, *solver, &tasks);
  }
  if (options.method == ReconstructMethod::kPlcr && options.joint_anchors) {
    std::stable_sort(tasks.begin(), tasks.end(), [](const Task& a, const Task& b) { return a.score < b.score; });
    const size_t keep = static_cast<size_t>(options.anchor_candidates) * cameras.size() +
                        static_cast<size_t>(options.free_starts) * cameras.size();
    if (tasks.size() > keep) tasks.resize(keep);
  }
  return tasks;
}

// Every task's run, in the task order (so the result does not depend on how
// they were scheduled); with parallel_runs, in the caller's TBB arena, each
// camera's runs from a solver of their own (its prior scale), the Gram cache
// filled before so that the runs only read it.
std::vector<Solver::Run> RunTasks(const ReconstructOptions& options, const std::vector<Task>& tasks,
                                  const std::vector<WeakPerspectiveCamera>& cameras, Solver* solver) {
  std::vector<Solver::Run> task_runs(tasks.size());
  auto run_task = [&](const Solver& s, size_t i) {
    const Task& task = tasks[i];
    task_runs[i] = task.anchor >= 0 ? s.Solve(task.start, task.anchor, task.path)
                                    : s.Solve(task.start, -1, task.path, -1 - task.anchor);
  };
  if (options.parallel_runs && tasks.size() > 1) {
    solver->EnsureAllGrams();
    std::vector<Solver> solvers(cameras.size(), *solver);
    for (size_t k = 0; k < cameras.size(); ++k) solvers[k].prior_scale2 = PriorScale2(options, cameras[k]);
    ParallelForInCurrentArena(static_cast<int>(tasks.size()),
                              [&](int i) { run_task(solvers[tasks[i].camera_index], static_cast<size_t>(i)); });
  } else {
    for (size_t i = 0; i < tasks.size(); ++i) {
      solver->prior_scale2 = PriorScale2(options, cameras[tasks[i].camera_index]);
      run_task(*solver, i);
    }
  }
  return task_runs;
}

// The runs that count (not an anchor-free start beyond the first that found
// no basis), each with its camera and, in *run_of, its place among its
// camera's tasks.
std::vector<Solver::Run> KeptRuns(const std::vector<Task>& tasks, size_t num_cameras,
                                  std::vector<Solver::Run>& task_runs, std::vector<int>* run_of) {
  std::vector<Solver::Run> runs;
  std::vector<int> tasks_per_camera(num_cameras, 0);
  for (size_t i = 0; i < tasks.size(); ++i) {
    const Task& task = tasks[i];
    const int place = tasks_per_camera[task.camera_index]++;
    Solver::Run& run = task_runs[i];
    if (task.anchor < -1 && run.result.termination == Termination::kNoMoreBases && run.result.selected_bases.empty())
      continue;
    run.result.camera_candidate = static_cast<int>(task.camera_index);
    runs.push_back(std::move(run));
    run_of->push_back(place);
  }
  return runs;
}

// Each run's score (options.run_selection; lower is better, NaN as infinity).
std::vector<double> RunScores(const ReconstructOptions& options, const ReconstructionModel& model,
                              const std::vector<Solver::Run>& runs, double target_norm2) {
  std::vector<double> scores(runs.size());
  for (size_t i = 0; i < runs.size(); ++i) {
    const Solver::Run& run = runs[i];
    double score = run.objective;
    if (options.run_selection == RunSelection::kPlausible) {
      score = std::log(std::max(run.objective / target_norm2, 1e-12));
      if (options.bone_weight > 0)
        score += options.bone_weight * std::log(std::max(model.BoneLengthDeviation(run.result.joints_in_model), 1e-9));
      if (options.density_weight > 0)
        score += options.density_weight * model.TreeNegLogDensity(ToPoseVector(run.result.joints_in_model)) / kPoseDim;
    }
    scores[i] = std::isnan(score) ? kInf : score;
  }
  return scores;
}

// The runs' order by score; ties keep the task order.
std::vector<size_t> RunOrder(const std::vector<double>& scores) {
  std::vector<size_t> order(scores.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return scores[a] < scores[b]; });
  return order;
}

// The best max_hypotheses runs, best first, their cameras back in pixels.
std::vector<PoseHypothesis> Hypotheses(const ReconstructOptions& options, const std::vector<Solver::Run>& runs,
                                       const std::vector<size_t>& order, const std::vector<double>& scores,
                                       const std::vector<int>& run_of, double unit, double target_norm2) {
  std::vector<PoseHypothesis> hypotheses;
  for (size_t i = 0; i < order.size() && static_cast<int>(i) < options.max_hypotheses; ++i) {
    const Solver::Run& run = runs[order[i]];
    PoseHypothesis h;
    h.joints_in_model = run.result.joints_in_model;
    h.camera = run.result.camera;
    h.camera.scale *= unit;
    h.camera.translation *= unit;
    h.objective = run.objective / target_norm2;
    h.score = scores[order[i]];
    h.relative_error = run.result.relative_error;
    h.anchor_node = run.result.anchor_node;
    h.camera_candidate = run.result.camera_candidate;
    h.run = run_of[order[i]];
    hypotheses.push_back(h);
  }
  return hypotheses;
}

// The result back in pixels; false (and the result failed) when it is not finite.
bool FinishResult(double unit, ReconstructResult* result) {
  result->camera.scale *= unit;
  result->camera.translation *= unit;
  result->reprojection_rmse *= unit;
  if (!result->joints_in_model.allFinite() || !result->coefficients.allFinite() ||
      !(std::isfinite(result->camera.scale) && result->camera.scale > 0) || !result->camera.rotation.allFinite() ||
      !result->camera.translation.allFinite() || !std::isfinite(result->reprojection_rmse)) {
    Fail(result, Termination::kDegeneratePoints);
    return false;
  }
  return true;
}

bool ReconstructOnce(const ReconstructOptions& options, const ReconstructionModel& model, const Observation& input,
                     ReconstructResult* result, const WarmStart* warm_start_in) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("reconstruct options", why);
  Frame frame;
  Eigen::Vector2d low, high;
  if (!CollectObservedJoints(input, &frame, &low, &high)) {
    Fail(result, Termination::kNonFiniteInput);
    return false;
  }
  const double unit = SolvingUnit(frame, low, high);
  Observation observation = input;
  observation.keypoints_in_image /= unit;
  WarmStart warm_copy;
  const WarmStart* warm_start = nullptr;
  if (warm_start_in) {
    warm_copy = *warm_start_in;
    warm_copy.camera.scale /= unit;
    warm_copy.camera.translation /= unit;
    warm_start = &warm_copy;
  }
  if (static_cast<int>(frame.joints.size()) < options.min_observed_joints) {
    Fail(result, Termination::kTooFewJoints);
    return false;
  }
  WeightTarget(observation, model.model().global_mean, &frame);
  if (const std::optional<Termination> degenerate = CheckSpansPlane(frame)) {
    Fail(result, *degenerate);
    return false;
  }

  const bool tree = options.method != ReconstructMethod::kRamakrishna;
  const Dictionary& dictionary = tree ? model.tree_dictionary() : model.category_dictionary();
  if (dictionary.bases.cols() == 0) throw InputError("model", "has no per-category blocks for the ramakrishna method");
  std::vector<WeakPerspectiveCamera> cameras =
      TorsoCameras(options, ToJointPositions(model.model().global_mean), observation);
  if (warm_start) PutWarmCameraFirst(options, *warm_start, &cameras);
  if (cameras.empty()) {
    Fail(result, Termination::kNoCamera);
    return false;
  }

  Solver solver{options, model, observation, frame, dictionary};
  const std::vector<Task> tasks = PlanTasks(options, model, frame, cameras, warm_start, &solver);
  std::vector<Solver::Run> task_runs = RunTasks(options, tasks, cameras, &solver);
  std::vector<int> run_of;  // per run: its place among its camera's tasks
  std::vector<Solver::Run> runs = KeptRuns(tasks, cameras.size(), task_runs, &run_of);
  // The lowest score (options.run_selection) wins; ties keep the task order.
  const double target_norm2 = frame.target_norm * frame.target_norm;
  const std::vector<double> scores = RunScores(options, model, runs, target_norm2);
  const std::vector<size_t> order = RunOrder(scores);
  std::vector<PoseHypothesis> hypotheses = Hypotheses(options, runs, order, scores, run_of, unit, target_norm2);
  Solver::Run best = runs.empty() ? Solver::Run{} : std::move(runs[order.front()]);
  *result = std::move(best.result);
  result->hypotheses = std::move(hypotheses);
  result->score = runs.empty() ? kInf : scores[order.front()];
  result->pmp_runs = static_cast<int>(tasks.size());
  result->search = warm_start ? SearchKind::kWarm : SearchKind::kCold;
  return FinishResult(unit, result);
}

}  // namespace

namespace {

bool ReconstructWithBody(const ReconstructOptions& options, const ReconstructionModel& model,
                         const Observation& observation, ReconstructResult* result, const WarmStart* warm_start) {
  if (options.body_passes == 0) return ReconstructOnce(options, model, observation, result, warm_start);
  std::string why;
  if (!options.Check(&why)) throw OptionError("reconstruct options", why);
  if (!ReconstructOnce(options, model, observation, result, warm_start)) return false;
  for (int pass = 0; pass < options.body_passes; ++pass) {
    const BodyScales body = FitBodyScales(result->joints_in_model, result->camera, observation, options.body);
    ReconstructResult again;
    const Observation moved = ToModelBody(observation, result->joints_in_model, result->camera, body);
    if (!ReconstructOnce(options, model, moved, &again, warm_start)) {
      result->pmp_runs += again.pmp_runs;
      break;  // keep the last good one
    }
    again.pmp_runs += result->pmp_runs;
    *result = std::move(again);
  }
  // The person's proportions, the camera's translation refitted to them.
  Eigen::Vector2d waist_in_image;
  const BodyScales body =
      FitBodyScales(result->joints_in_model, result->camera, observation, options.body, &waist_in_image);
  result->joints_in_model = ScaleBones(result->joints_in_model, BoneScales(body));
  result->camera.translation = waist_in_image - result->camera.Projection() * result->joints_in_model.col(kWaist);
  result->body_scales = body;
  const double error = ReprojectionError(result->camera, result->joints_in_model, observation);
  double weight = 0;
  for (int l = 0; l < kNumJoints; ++l) weight += observation.weights[l] > 0 ? observation.weights[l] : 0.0;
  if (weight > 0) {
    const double rmse = std::sqrt(error / weight);
    if (result->reprojection_rmse > 0) result->relative_error *= rmse / result->reprojection_rmse;
    result->reprojection_rmse = rmse;
  }
  return true;
}

// Every pass of one search: with keypoint offsets, a first pass for the
// camera, the detector's points moved to the model's joints and a second pass
// warm started from the first; then the body passes (ReconstructWithBody).
bool ReconstructPasses(const ReconstructOptions& options, const ReconstructionModel& model,
                       const Observation& observation, ReconstructResult* result, const WarmStart* warm_start) {
  if (!options.keypoint_offsets || options.keypoint_offsets->IsZero())
    return ReconstructWithBody(options, model, observation, result, warm_start);
  // First pass: the camera. Then the detector's points moved to the model's joints.
  if (!ReconstructOnce(options, model, observation, result, warm_start)) return false;
  const Observation moved = ToModelJoints(observation, result->camera, *options.keypoint_offsets);
  WarmStart first;
  first.anchor_node = result->anchor_node;
  first.camera = result->camera;
  const SearchKind search = result->search;
  const int first_runs = result->pmp_runs;
  ReconstructResult again;
  if (!ReconstructWithBody(options, model, moved, &again, &first)) {
    result->pmp_runs += again.pmp_runs;
    return true;  // keep the first pass
  }
  *result = std::move(again);
  result->search = search;
  result->pmp_runs += first_runs;
  return true;
}

}  // namespace

const char* TerminationName(Termination termination) {
  switch (termination) {
    case Termination::kNone: return "none";
    case Termination::kTolerance: return "tolerance";
    case Termination::kMaxBases: return "max_bases";
    case Termination::kNoMoreBases: return "no_more_bases";
    case Termination::kTooFewJoints: return "too_few_joints";
    case Termination::kNonFiniteInput: return "non_finite_input";
    case Termination::kDegeneratePoints: return "degenerate_points";
    case Termination::kNoCamera: return "no_camera";
  }
  return "none";
}

bool Reconstruct(const ReconstructOptions& options, const ReconstructionModel& model, const Observation& observation,
                 ReconstructResult* result, const WarmStart* warm_start) {
  if (!warm_start) return ReconstructPasses(options, model, observation, result, nullptr);
  std::string why;
  if (!options.Check(&why)) throw OptionError("reconstruct options", why);
  ReconstructOptions warm_options = options;
  if (options.warm_anchor_candidates > 0) warm_options.anchor_candidates = options.warm_anchor_candidates;
  if (options.warm_free_starts >= 0) warm_options.free_starts = options.warm_free_starts;
  ReconstructResult warm;
  bool warm_ok;
  if (options.keypoint_offsets && !options.keypoint_offsets->IsZero()) {
    // The previous frame's camera moves the detector's points: one pass.
    const Observation moved = ToModelJoints(observation, warm_start->camera, *options.keypoint_offsets);
    warm_ok = ReconstructWithBody(warm_options, model, moved, &warm, warm_start);
  } else {
    warm_ok = ReconstructWithBody(warm_options, model, observation, &warm, warm_start);
  }
  warm.search = SearchKind::kWarm;
  const bool bounded = std::isfinite(warm_start->score) && !std::isinf(options.warm_fallback);
  if (warm_ok && !(bounded && warm.score > warm_start->score + options.warm_fallback)) {
    *result = std::move(warm);
    return true;
  }
  ReconstructResult cold;
  const bool cold_ok = ReconstructPasses(options, model, observation, &cold, nullptr);
  const int all_runs = warm.pmp_runs + cold.pmp_runs;
  if (cold_ok && (!warm_ok || !(warm.score <= cold.score))) {
    *result = std::move(cold);
  } else if (warm_ok) {
    *result = std::move(warm);
  } else {
    *result = std::move(cold);
    result->pmp_runs = all_runs;
    return false;
  }
  result->search = SearchKind::kWarmThenCold;
  result->pmp_runs = all_runs;
  return true;
}

}  // namespace plcr
