#include "eval/protocol.h"
#include "internal/rounds.h"
#include "reconstruct/methods.h"

#include "skeleton/pose_error.h"
#include "util/option_names.h"
#include "util/error.h"
#include "util/parallel.h"
#include "util/stats.h"
#include "util/timer.h"

#include <numbers>
#include <Eigen/Geometry>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <set>
#include <thread>

namespace plcr {
namespace {

constexpr const char* kSkeletonFloorRow = "skeleton_floor";

std::string NoiseKey(double k) { return fmt::format("{}", k); }

}  // namespace

bool EvalOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (protocol != "paper" && protocol != "loso" && protocol != "cross" && protocol != "sequence")
    return fail(
        fmt::format("{} must be paper, loso, cross or sequence, got '{}'", OptionName("eval.protocol"), protocol));
  if (clip_frames < 3 || clip_frames > 100000)
    return fail(fmt::format("{} must be in [3, 100000], got {}", OptionName("eval.clip_frames"), clip_frames));
  if (clips_per_trial < 1 || clips_per_trial > 1000)
    return fail(fmt::format("{} must be in [1, 1000], got {}", OptionName("eval.clips_per_trial"), clips_per_trial));
  if (protocol == "sequence" && methods.size() > 1)
    return fail(
        fmt::format("{}: the sequence protocol runs one method, got {}", OptionName("eval.methods"), methods.size()));
  if (folds < 2 || folds > 100)
    return fail(fmt::format("{} must be in [2, 100], got {}", OptionName("eval.folds"), folds));
  if (stride < 0)
    return fail(fmt::format("{} must be >= 0 (0 = by {}), got {}", OptionName("eval.stride"),
                            OptionName("eval.pose_rate"), stride));
  if (stride == 0 && !(pose_rate > 0 && pose_rate <= 1000))
    return fail(fmt::format("{} must be in (0, 1000] Hz, got {}", OptionName("eval.pose_rate"), pose_rate));
  if (max_poses_per_round < 0) return fail(OptionName("eval.max_poses_per_round") + " must be >= 0");
  if (threads < 0) return fail(OptionName("eval.threads") + " must be >= 0");
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    return fail(
        fmt::format("{} must be I/N with 0 <= I < N, got {}/{}", OptionName("eval.shard"), shard_index, shard_count));
  for (double k : noise)
    if (!(k >= 0 && k <= 1))
      return fail(fmt::format("{} levels must be in [0, 1], got {}", OptionName("eval.noise"), k));
  for (double l : lambdas)
    if (!(l >= 0)) return fail(fmt::format("{} must be >= 0, got {}", OptionName("eval.lambdas"), l));
  if (!(subject_height_px > 0)) return fail("subject_height_px must be > 0");
  for (const std::string& m : EffectiveMethods()) {
    ReconstructOptions o;
    std::string why;
    if (!ReconstructOptionsForMethod(m, &o, &why)) return fail(OptionName("eval.methods") + ": " + why);
  }
  for (const std::string& m : EffectiveNoiseMethods()) {
    ReconstructOptions o;
    std::string why;
    if (!ReconstructOptionsForMethod(m, &o, &why)) return fail(OptionName("eval.noise_methods") + ": " + why);
  }
  std::string train_error;
  if (!train.Check(&train_error)) return fail("training options: " + train_error);
  return true;
}

std::vector<std::string> EvalOptions::EffectiveMethods() const {
  if (!methods.empty()) return methods;
  std::vector<std::string> m;
  for (double l : lambdas) m.push_back(fmt::format("plcr_lambda_{}", l));
  // The compared presets (reconstruct/methods.h), the default's under the name "default", last.
  for (const std::string& name : ComparedMethodRows()) m.push_back(name);
  return m;
}

std::vector<std::string> EvalOptions::EffectiveNoiseMethods() const {
  if (!noise_methods.empty()) return noise_methods;
  return NoiseMethodNames();
}

double StandingHeight(const SkeletonNormalizer& s) {
  const auto& l = s.mean_bone_length();
  // ankle -> knee -> hip, waist -> spine -> chest -> neck -> head -> head_top.
  return l[kRAnkle - 1] + l[kRKnee - 1] + l[kSpine - 1] + l[kChest - 1] + l[kNeck - 1] + l[kHead - 1] + l[kHeadTop - 1];
}

WeakPerspectiveCamera ProtocolCamera(uint64_t seed, int round, int index, double scale) {
  std::mt19937_64 rng(SplitMix(seed * 0x100000001B3ULL ^ SplitMix(static_cast<uint64_t>(round) << 32 | index)));
  std::uniform_real_distribution<double> azimuth_dist(0.0, 2 * std::numbers::pi);
  std::normal_distribution<double> elevation_dist(10.0, 10.0), roll_dist(0.0, 5.0), centre_dist(0.0, 20.0);
  const double az = azimuth_dist(rng), el = elevation_dist(rng) * std::numbers::pi / 180,
               roll = roll_dist(rng) * std::numbers::pi / 180;
  // From the subject towards the camera, y up; the camera looks back along -u.
  const Eigen::Vector3d u(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  const Eigen::Vector3d forward = -u;
  Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized();
  Eigen::Vector3d down = forward.cross(right);
  const Eigen::Vector3d r2 = std::cos(roll) * right + std::sin(roll) * down;
  const Eigen::Vector3d d2 = -std::sin(roll) * right + std::cos(roll) * down;
  WeakPerspectiveCamera camera;
  camera.rotation.row(0) = r2;
  camera.rotation.row(1) = d2;
  camera.rotation.row(2) = forward;
  camera.scale = scale;
  camera.translation = Eigen::Vector2d(320 + centre_dist(rng), 240 + centre_dist(rng));
  return camera;
}

std::vector<int> NearestSubspacePath(const PoseModel& model, const PoseVector& pose) {
  std::vector<int> path = {0};
  int node = 0;
  while (!model.nodes[node].children.empty()) {
    int best = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    for (int child : model.nodes[node].children) {
      const NodeBlock& b = model.blocks[child];
      const int skip = b.has_mean_column ? 1 : 0;
      const Eigen::MatrixXd pcs = b.bases.rightCols(b.bases.cols() - skip);
      const Eigen::VectorXd offset = pose - b.node_mean;
      const double distance = (offset - pcs * (pcs.transpose() * offset)).squaredNorm();
      if (distance < best_distance) {
        best_distance = distance;
        best = child;
      }
    }
    node = best;
    path.push_back(node);
  }
  return path;
}

CategoryFigures EvalReport::Figures(const std::string& method, const std::string& category) const {
  return NoiseFigures(method, "", category);
}

CategoryFigures EvalReport::NoiseFigures(const std::string& method, const std::string& k,
                                         const std::string& category) const {
  CategoryFigures f;
  const std::vector<ErrorSums>* sums = nullptr;
  if (k.empty()) {
    auto it = by_round.find(method);
    if (it == by_round.end()) return f;
    sums = &it->second;
  } else {
    auto it = noise_by_round.find(method);
    if (it == noise_by_round.end() || !it->second.count(k)) return f;
    sums = &it->second.at(k);
  }
  if (category == "pooled") {
    ErrorSums total;
    for (const ErrorSums& s : *sums) total.Add(s);
    if (total.poses == 0) return f;
    return {total.error_sum / total.poses,
            static_cast<double>(total.hits) / total.poses,
            total.mean_joint_sum / total.poses,
            10.0 * total.pa_mpjpe_sum / total.poses,
            total.poses,
            total.failures};
  }
  // Unweighted mean of parts: the categories for "all", the category's cells otherwise.
  int n = 0;
  auto add = [&](const CategoryFigures& part) {
    f.rec_error += part.rec_error;
    f.rec_rate += part.rec_rate;
    f.mpjpe += part.mpjpe;
    f.pa_mpjpe_mm += part.pa_mpjpe_mm;
    f.poses += part.poses;
    f.failures += part.failures;
    ++n;
  };
  if (category == "all") {
    for (const std::string& c : categories)
      if (const CategoryFigures cf = NoiseFigures(method, k, c); cf.poses > 0) add(cf);
  } else {
    for (size_t c = 0; c < cells.size() && c < sums->size(); ++c) {
      const ErrorSums& s = (*sums)[c];
      if (cells[c].category != category || s.poses == 0) continue;
      add({s.error_sum / s.poses, static_cast<double>(s.hits) / s.poses, s.mean_joint_sum / s.poses,
           10.0 * s.pa_mpjpe_sum / s.poses, s.poses, s.failures});
    }
  }
  if (n > 0) {
    f.rec_error /= n;
    f.rec_rate /= n;
    f.mpjpe /= n;
    f.pa_mpjpe_mm /= n;
  }
  return f;
}

namespace {

// The methods as the report lists them (with the oracle and skeleton-floor
// rows), their options, and which row gives the anchor statistics.
struct MethodSetup {
  std::vector<ReconstructOptions> method_options;  // per real method (report.methods[0, real_methods))
  std::vector<ReconstructOptions> noise_options;   // per report.noise_methods
  size_t real_methods = 0;                         // rows run as methods; the oracle and skeleton-floor rows follow
  int anchor_slot = -1;                            // the row of report.anchor_method, -1 if not run
};

// Fills the report's methods, noise methods and anchor method.
MethodSetup SetUpMethods(const EvalOptions& options, EvalReport* report) {
  MethodSetup setup;
  report->methods = options.EffectiveMethods();
  report->noise_methods = options.EffectiveNoiseMethods();
  setup.method_options.resize(report->methods.size());
  setup.noise_options.resize(report->noise_methods.size());
  for (size_t m = 0; m < report->methods.size(); ++m) {
    ReconstructOptionsForMethod(report->methods[m], &setup.method_options[m]);
    if (options.oracle) setup.method_options[m].max_hypotheses = std::numeric_limits<int>::max();
  }
  setup.real_methods = report->methods.size();
  if (options.oracle)
    for (size_t m = 0; m < setup.real_methods; ++m) report->methods.push_back(report->methods[m] + "/oracle");
  if (options.skeleton_floor) report->methods.push_back(kSkeletonFloorRow);
  for (size_t m = 0; m < report->noise_methods.size(); ++m)
    ReconstructOptionsForMethod(report->noise_methods[m], &setup.noise_options[m]);
  // Anchor statistics come from the default method when it uses the tree's anchor.
  ReconstructOptions default_options;
  ReconstructOptionsForMethod("default", &default_options);
  report->anchor_method = default_options.method == ReconstructMethod::kPlcr ? DefaultMethodName() : "plcr_lambda_0.2";
  for (size_t m = 0; m < report->methods.size(); ++m)
    if (report->methods[m] == report->anchor_method ||
        (report->methods[m] == "default" && report->anchor_method == DefaultMethodName()))
      setup.anchor_slot = static_cast<int>(m);
  return setup;
}

// Cells: per round, one per category it tests, in the order of the rows
// (appended to report->cells); returns per round category -> cell.
std::vector<std::map<std::string, int>> AssignCells(const std::vector<RoundPlan>& plans, EvalReport* report) {
  std::vector<std::map<std::string, int>> cell_of(plans.size());
  for (size_t r = 0; r < plans.size(); ++r)
    for (const std::string& c : report->categories)
      for (const DatasetTrial* t : plans[r].test)
        if (t->entry.category == c) {
          cell_of[r][c] = static_cast<int>(report->cells.size());
          report->cells.push_back({static_cast<int>(r), c});
          break;
        }
  return cell_of;
}

// One round's test poses with their cells, evenly thinned to at most max_poses_per_round.
struct RoundSplit {
  std::vector<JointPositions> test;
  std::vector<int> test_cell;  // per test pose
};

RoundSplit SplitRound(const RoundPlan& plan, const std::map<std::string, int>& cell_of, const EvalOptions& options) {
  RoundSplit s;
  for (const DatasetTrial* t : plan.test) {
    s.test.insert(s.test.end(), t->clip.joints_in_world.begin(), t->clip.joints_in_world.end());
    s.test_cell.insert(s.test_cell.end(), t->clip.joints_in_world.size(), cell_of.at(t->entry.category));
  }
  if (options.max_poses_per_round > 0 && static_cast<int>(s.test.size()) > options.max_poses_per_round) {
    std::vector<JointPositions> subset;
    std::vector<int> subset_cell;
    for (int i = 0; i < options.max_poses_per_round; ++i) {
      const size_t at = static_cast<size_t>(i) * s.test.size() / options.max_poses_per_round;
      subset.push_back(s.test[at]);
      subset_cell.push_back(s.test_cell[at]);
    }
    s.test = std::move(subset);
    s.test_cell = std::move(subset_cell);
  }
  return s;
}

// The figures of some test poses (one chunk of a round's parallel loop),
// merged into the report once the chunk is done.
struct PartialSums {
  std::map<std::pair<std::string, int>, ErrorSums> by_cell;                      // (method, cell)
  std::map<std::string, std::map<std::string, std::map<int, ErrorSums>>> noise;  // method, k, cell
  std::map<std::string, std::array<double, kNumJoints>> joint;                   // method -> per-joint sum
  std::map<std::string, std::vector<double>> time_us;                            // method -> per call
  std::map<int, int> depth, distance;  // anchor depth, node-path distance -> count

  void Add(const std::string& method, int cell, const PoseError& e, double threshold, bool failed) {
    by_cell[{method, cell}].Add(e.max_joint, e.mean_joint, e.pa_mpjpe_17, e.max_joint < threshold, failed);
    auto& joint_sum = joint.try_emplace(method, std::array<double, kNumJoints>{}).first->second;
    for (int l = 0; l < kNumJoints; ++l) joint_sum[l] += e.per_joint[l];
  }
};

// What every test pose of a round shares.
struct RoundContext {
  const EvalOptions& options;
  const EvalReport& report;
  const MethodSetup& setup;
  const ReconstructionModel& model;
  size_t round;             // index in the plans
  double scale;             // of the protocol camera
  JointPositions fallback;  // the pose scored when a method fails
};

// Evaluates test pose i (`pose`, in `cell`): every method on its clean
// projection (with the oracle, skeleton-floor and anchor statistics), then the
// noise methods at each noise level k > 0.
void EvaluateTestPose(const RoundContext& ctx, int i, const JointPositions& pose, int cell, PartialSums* sums) {
  const EvalOptions& options = ctx.options;
  const EvalReport& report = ctx.report;
  const PoseModel& pose_model = ctx.model.model();
  // Diagnostic: the same pose on the model's body (bone lengths, rigid shapes).
  const JointPositions truth =
      options.test_at_model_skeleton ? ToJointPositions(PrepareTrainingPose(pose_model.skeleton, pose)) : pose;
  WeakPerspectiveCamera camera = ProtocolCamera(options.seed, static_cast<int>(ctx.round), i, ctx.scale);
  const Eigen::Vector3d centroid = truth.rowwise().mean();
  camera.translation -= camera.Projection() * centroid;
  Observation clean;
  clean.keypoints_in_image = camera.Project(truth);
  auto run = [&](const ReconstructOptions& o, const Observation& obs, double* seconds, ReconstructResult* res) {
    const auto start = std::chrono::steady_clock::now();
    const bool ok = Reconstruct(o, ctx.model, obs, res);
    *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const PoseError e = EvaluatePose(ok ? res->joints_in_model : ctx.fallback, truth);
    return std::make_pair(e, !ok);
  };
  for (size_t m = 0; m < ctx.setup.real_methods; ++m) {
    const std::string& name = report.methods[m];
    ReconstructResult res;
    double seconds = 0;
    const auto [e, failed] = run(ctx.setup.method_options[m], clean, &seconds, &res);
    sums->Add(name, cell, e, options.threshold, failed);
    sums->time_us[name].push_back(seconds * 1e6);
    if (options.oracle) {
      PoseError oracle = e;
      for (const PoseHypothesis& h : res.hypotheses)
        if (const PoseError he = EvaluatePose(h.joints_in_model, truth); he.max_joint < oracle.max_joint) oracle = he;
      sums->Add(report.methods[ctx.setup.real_methods + m], cell, oracle, options.threshold, failed);
    }
    if (static_cast<int>(m) == ctx.setup.anchor_slot && res.success && res.anchor_node >= 0) {
      ++sums->depth[res.anchor_depth];
      const std::vector<int> path = NearestSubspacePath(pose_model, PrepareTrainingPose(pose_model.skeleton, truth));
      int distance = 1 << 20;
      for (int node : path) distance = std::min(distance, ctx.model.NodeDistance(res.anchor_node, node));
      ++sums->distance[distance];
    }
  }
  if (options.skeleton_floor) {
    // The truth itself at the model's bone lengths and rigid shapes: what
    // no pose of the model's skeleton can do better than.
    const PoseError e = EvaluatePose(ToJointPositions(PrepareTrainingPose(pose_model.skeleton, truth)), truth);
    sums->Add(kSkeletonFloorRow, cell, e, options.threshold, false);
  }
  // Noise levels: k = 0 is the clean run above.
  const double min_x = clean.keypoints_in_image.row(0).minCoeff(), max_x = clean.keypoints_in_image.row(0).maxCoeff();
  for (size_t kn = 0; kn < options.noise.size(); ++kn) {
    const double k = options.noise[kn];
    if (k <= 0) continue;
    std::mt19937_64 rng(SplitMix(options.seed ^ SplitMix((ctx.round << 40) ^ (static_cast<uint64_t>(i) << 8) ^ kn)));
    std::normal_distribution<double> normal(0.0, k * (max_x - min_x));
    Observation noisy = clean;
    for (int l = 0; l < kNumJoints; ++l) noisy.keypoints_in_image.col(l) += Eigen::Vector2d(normal(rng), normal(rng));
    for (size_t m = 0; m < report.noise_methods.size(); ++m) {
      ReconstructResult res;
      double seconds = 0;
      const auto [e, failed] = run(ctx.setup.noise_options[m], noisy, &seconds, &res);
      sums->noise[report.noise_methods[m]][NoiseKey(k)][cell].Add(e.max_joint, e.mean_joint, e.pa_mpjpe_17,
                                                                  e.max_joint < options.threshold, failed);
    }
  }
}

// Adds a chunk's figures to the report's (the caller holds the merge lock).
void MergeSums(const PartialSums& from, EvalReport* report) {
  for (const auto& [key, s] : from.by_cell) report->by_round[key.first][static_cast<size_t>(key.second)].Add(s);
  for (const auto& [m, levels] : from.noise)
    for (const auto& [k, cells] : levels)
      for (const auto& [c, s] : cells) report->noise_by_round[m][k][static_cast<size_t>(c)].Add(s);
  for (const auto& [m, joints] : from.joint)
    for (int l = 0; l < kNumJoints; ++l) report->per_joint_sum[m][l] += joints[l];
  for (const auto& [m, t] : from.time_us) report->timing_us[m].insert(report->timing_us[m].end(), t.begin(), t.end());
  for (const auto& [d, c] : from.depth) report->anchor_depth_count[d] += c;
  for (const auto& [d, c] : from.distance) report->node_path_distance_count[d] += c;
}

// One round: trains its model, tests every test pose (in parallel, in the
// caller's arena), merges the figures into the report and reports progress.
void RunRound(const std::vector<RoundPlan>& plans, size_t r, const std::map<std::string, int>& cell_of,
              const EvalOptions& options, const MethodSetup& setup, int threads, const EvalProgress& progress,
              EvalReport* report) {
  EvalRound round = plans[r].info;
  round.index = static_cast<int>(r);
  const RoundSplit split = SplitRound(plans[r], cell_of, options);
  round.test_poses = static_cast<int>(split.test.size());
  Timer train_timer;
  const ReconstructionModel model(TrainRoundModel(plans[r], options, threads, &round.train_poses));
  round.train_seconds = train_timer.Seconds();
  const RoundContext ctx{options,
                         *report,
                         setup,
                         model,
                         r,
                         options.subject_height_px / StandingHeight(model.model().skeleton),
                         ToJointPositions(model.model().global_mean)};

  Timer test_timer;
  std::mutex merge_mutex;
  tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(split.test.size()), 4),
                    [&](const tbb::blocked_range<int>& range) {
                      PartialSums sums;
                      for (int i = range.begin(); i < range.end(); ++i)
                        EvaluateTestPose(ctx, i, split.test[i], split.test_cell[i], &sums);
                      std::lock_guard<std::mutex> lock(merge_mutex);
                      MergeSums(sums, report);
                    });
  report->rounds.push_back(round);
  report->test_poses += round.test_poses;
  if (progress) {
    const std::string head = report->methods[setup.real_methods - 1];
    ErrorSums s;
    for (const auto& [c, cell] : cell_of) {
      s.hits += report->by_round[head][static_cast<size_t>(cell)].hits;
      s.poses += report->by_round[head][static_cast<size_t>(cell)].poses;
    }
    progress(fmt::format("round {}/{} {}: train {} poses ({:.1f} s), test {} poses ({:.1f} s); {} rec_rate {:.1f}%",
                         r + 1, plans.size(), round.name, round.train_poses, round.train_seconds, round.test_poses,
                         test_timer.Seconds(), head, s.poses ? 100.0 * s.hits / s.poses : 0.0));
  }
}

}  // namespace

EvalReport RunEvaluation(const Dataset& train_data, const Dataset& test_data, const EvalOptions& options,
                         const EvalProgress& progress) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("eval", why);
  Timer total_timer;
  EvalReport report;
  report.options = options;
  const MethodSetup setup = SetUpMethods(options, &report);
  const std::vector<RoundPlan> plans = PlanRounds(train_data, test_data, options, &report.categories);
  const std::vector<std::map<std::string, int>> cell_of = AssignCells(plans, &report);
  for (const std::string& m : report.methods) {
    report.by_round[m].assign(report.cells.size(), ErrorSums{});
    report.per_joint_sum[m].fill(0.0);
  }
  for (const std::string& m : report.noise_methods)
    for (double k : options.noise)
      if (k > 0) report.noise_by_round[m][NoiseKey(k)].assign(report.cells.size(), ErrorSums{});
  report.planned_rounds = static_cast<int>(plans.size());

  // Training and testing use at most `threads` threads: an arena of that many.
  const int threads = ResolveThreads(options.threads);
  RunInArena(threads, [&] {
    for (size_t r = 0; r < plans.size(); ++r) {
      if (static_cast<int>(r) % options.shard_count != options.shard_index) continue;  // another shard's
      RunRound(plans, r, cell_of[r], options, setup, threads, progress, &report);
    }
  });
  report.total_seconds = total_timer.Seconds();
  return report;
}

namespace {

// The Markdown report's sections, each appended to *s.

void AppendProtocolLine(const EvalReport& report, std::string* s) {
  const EvalOptions& o = report.options;
  const char* kind = o.protocol == "paper"  ? "the paper's leave-one-subject-out"
                     : o.protocol == "loso" ? "leave-one-subject-out over the test set"
                                            : "cross-dataset (train on the training sets, test on the test set)";
  *s += fmt::format("Protocol: {}, {} rounds, {} test poses, {}, seed {}, threshold {}{}.\n\n", kind,
                    report.rounds.size(), report.test_poses,
                    o.stride > 0 ? fmt::format("stride {}", o.stride) : fmt::format("{} poses per second", o.pose_rate),
                    o.seed, o.threshold,
                    o.max_poses_per_round > 0 ? fmt::format(", at most {} test poses per round", o.max_poses_per_round)
                                              : std::string());
  if (o.protocol != "paper") {
    *s += "Rounds:";
    for (const EvalRound& r : report.rounds)
      *s += fmt::format(" {} (train {}, test {});", r.name, r.train_poses, r.test_poses);
    *s += "\n\n";
  }
}

// "| first | ... |" with a column per method, and its "|---|" line (`lead` columns before the methods).
void AppendMethodHeader(const std::string& first, int lead, const std::vector<std::string>& methods, std::string* s) {
  *s += first;
  for (const std::string& m : methods) *s += " " + m + " |";
  *s += "\n|";
  for (int i = 0; i < lead; ++i) *s += "---|";
  for (size_t i = 0; i < methods.size(); ++i) *s += "---|";
  *s += "\n";
}

void AppendCategoryTable(const EvalReport& report, std::string* s) {
  *s +=
      "Table 2: reconstruction error and rate per category (mean over the category's rounds); pa_mpjpe_mm: "
      "PA-MPJPE over the 17 Human3.6M-style joints, mm\n\n";
  AppendMethodHeader("| category | metric |", 2, report.methods, s);
  std::vector<std::string> rows = report.categories;
  rows.push_back("all");
  rows.push_back("pooled");
  for (const std::string& c : rows) {
    const std::string label = c == "all" ? "mean of categories" : c == "pooled" ? "pooled (all poses)" : c;
    for (const char* metric : {"rec_error", "rec_rate", "mpjpe", "pa_mpjpe_mm"}) {
      *s += fmt::format("| {} | {} |", label, metric);
      for (const std::string& m : report.methods) {
        const CategoryFigures f = report.Figures(m, c);
        if (std::string(metric) == "rec_error")
          *s += fmt::format(" {:.3f} |", f.rec_error);
        else if (std::string(metric) == "rec_rate")
          *s += fmt::format(" {:.1f}% |", 100 * f.rec_rate);
        else if (std::string(metric) == "mpjpe")
          *s += fmt::format(" {:.3f} |", f.mpjpe);
        else
          *s += fmt::format(" {:.1f} |", f.pa_mpjpe_mm);
      }
      *s += "\n";
    }
  }
}

void AppendNoiseTable(const EvalReport& report, std::string* s) {
  const EvalOptions& o = report.options;
  *s += "\nTable 3: mean over categories under 2D noise (std = k x bounding-box width)\n\n| method | metric |";
  for (double k : o.noise) *s += fmt::format(" k={} |", k);
  *s += "\n|---|---|";
  for (size_t i = 0; i < o.noise.size(); ++i) *s += "---|";
  *s += "\n";
  for (const std::string& m : report.noise_methods)
    for (const char* metric : {"rec_error", "rec_rate"}) {
      *s += fmt::format("| {} | {} |", m, metric);
      for (double k : o.noise) {
        const CategoryFigures f = k > 0 ? report.NoiseFigures(m, NoiseKey(k), "all") : report.Figures(m, "all");
        const bool have = f.poses > 0;
        if (!have)
          *s += " - |";
        else if (std::string(metric) == "rec_error")
          *s += fmt::format(" {:.3f} |", f.rec_error);
        else
          *s += fmt::format(" {:.1f}% |", 100 * f.rec_rate);
      }
      *s += "\n";
    }
}

void AppendPerJointTable(const EvalReport& report, std::string* s) {
  AppendMethodHeader("\nFig. 3a: mean normalized error per joint (all test poses)\n\n| joint |", 1, report.methods, s);
  for (int l = 0; l < kNumJoints; ++l) {
    *s += fmt::format("| {} |", JointName(l));
    for (const std::string& m : report.methods)
      *s += fmt::format(" {:.3f} |", report.per_joint_sum.at(m)[l] / std::max(1, report.test_poses));
    *s += "\n";
  }
}

// A distribution over small integers as one row of percentages.
void AppendDistribution(const EvalReport& report, const char* title, const std::map<int, int>& counts, std::string* s) {
  int total = 0, top = 0;
  for (const auto& [d, c] : counts) {
    total += c;
    top = std::max(top, d);
  }
  *s += fmt::format("\n{} ({}, {} poses)\n\n|", title, report.anchor_method, total);
  for (int d = 0; d <= top; ++d) *s += fmt::format(" {} |", d);
  *s += "\n|";
  for (int d = 0; d <= top; ++d) *s += "---|";
  *s += "\n|";
  for (int d = 0; d <= top; ++d) {
    auto it = counts.find(d);
    *s += fmt::format(" {:.1f}% |", total ? 100.0 * (it == counts.end() ? 0 : it->second) / total : 0.0);
  }
  *s += "\n";
}

void AppendTimingTable(const EvalReport& report, std::string* s) {
  *s +=
      "\nTiming per reconstruction (all threads busy; `plcr bench` for single-thread figures)\n\n"
      "| method | median us | p95 us |\n|---|---|---|\n";
  for (const std::string& m : report.methods) {
    if (!report.timing_us.count(m)) continue;  // an oracle row
    const auto& t = report.timing_us.at(m);
    *s += fmt::format("| {} | {:.0f} | {:.0f} |\n", m, Quantile(t, 0.5), Quantile(t, 0.95));
  }
}

}  // namespace

std::string FormatMarkdown(const EvalReport& report) {
  std::string s;
  AppendProtocolLine(report, &s);
  AppendCategoryTable(report, &s);
  if (!report.noise_by_round.empty()) AppendNoiseTable(report, &s);
  AppendPerJointTable(report, &s);
  AppendDistribution(report, "Table 4: node-path distance between the anchor and the pose's own path",
                     report.node_path_distance_count, &s);
  AppendDistribution(report, "Table 5: anchor depth", report.anchor_depth_count, &s);
  AppendTimingTable(report, &s);
  s += fmt::format("\nEval wall time {:.1f} s.\n", report.total_seconds);
  return s;
}

nlohmann::json ToJson(const EvalReport& report) {
  using nlohmann::json;
  const EvalOptions& o = report.options;
  json j;
  json rounds = json::array();
  for (const EvalRound& r : report.rounds)
    rounds.push_back({{"category", r.category},
                      {"subject", r.subject},
                      {"name", r.name},
                      {"train_poses", r.train_poses},
                      {"test_poses", r.test_poses},
                      {"train_seconds", r.train_seconds}});
  json cells = json::array();
  for (const EvalReport::Cell& c : report.cells) cells.push_back({{"round", c.round}, {"category", c.category}});
  j["protocol"] = {{"name", o.protocol},
                   {"stride", o.stride},
                   {"pose_rate", o.pose_rate},
                   {"folds", o.folds},
                   {"categories", report.categories},
                   {"cells", cells},
                   {"seed", o.seed},
                   {"threshold", o.threshold},
                   {"max_poses_per_round", o.max_poses_per_round},
                   {"test_poses", report.test_poses},
                   {"subject_height_px", o.subject_height_px},
                   {"noise", o.noise},
                   {"default_method", DefaultMethodName()},
                   {"train_options", o.train.ToMap()},
                   {"rounds", rounds},
                   {"wall_seconds", report.total_seconds}};
  std::vector<std::string> rows = report.categories;
  rows.push_back("all");
  rows.push_back("pooled");
  auto figures = [](const CategoryFigures& f) {
    return json{{"rec_error", f.rec_error},     {"rec_rate", f.rec_rate}, {"mpjpe", f.mpjpe},
                {"pa_mpjpe_mm", f.pa_mpjpe_mm}, {"poses", f.poses},       {"failures", f.failures}};
  };
  for (const std::string& m : report.methods) {
    for (const std::string& c : rows) j["methods"][m][c] = figures(report.Figures(m, c));
    // Per cell, in the order of protocol.cells (what the category figures average;
    // in the paper's protocol a cell is a round).
    json per_round = json::array();
    for (const ErrorSums& s : report.by_round.at(m))
      per_round.push_back({{"rec_error", s.poses ? s.error_sum / s.poses : 0.0},
                           {"rec_rate", s.poses ? static_cast<double>(s.hits) / s.poses : 0.0},
                           {"mpjpe", s.poses ? s.mean_joint_sum / s.poses : 0.0},
                           {"pa_mpjpe_mm", s.poses ? 10.0 * s.pa_mpjpe_sum / s.poses : 0.0},
                           {"poses", s.poses},
                           {"failures", s.failures}});
    j["rounds"][m] = per_round;
  }
  for (const std::string& m : report.noise_methods)
    for (double k : o.noise) {
      const CategoryFigures f = k > 0 ? report.NoiseFigures(m, NoiseKey(k), "all") : report.Figures(m, "all");
      if (f.poses > 0) j["noise"][m][NoiseKey(k)] = {{"rec_error", f.rec_error}, {"rec_rate", f.rec_rate}};
    }
  auto shares = [](const std::map<int, int>& counts) {
    int total = 0;
    for (const auto& [d, c] : counts) total += c;
    json out = json::object();
    for (const auto& [d, c] : counts) out[std::to_string(d)] = total ? static_cast<double>(c) / total : 0.0;
    return out;
  };
  j["anchor_method"] = report.anchor_method;
  j["anchor_depth"] = shares(report.anchor_depth_count);
  j["node_path_distance"] = shares(report.node_path_distance_count);
  for (const std::string& m : report.methods) {
    for (int l = 0; l < kNumJoints; ++l)
      j["per_joint"][m][std::string(JointName(l))] = report.per_joint_sum.at(m)[l] / std::max(1, report.test_poses);
    if (!report.timing_us.count(m)) continue;  // an oracle row
    const auto& t = report.timing_us.at(m);
    j["timing"][m] = {{"median_us", Quantile(t, 0.5)}, {"p95_us", Quantile(t, 0.95)}};
  }
  return j;
}

}  // namespace plcr
