// plcr bench: single-thread reconstruction time per method on held-out CMU
// poses (the manifest's `opt` trials, which the bundled model was not trained
// on), under the eval protocol's cameras.
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "skeleton/pose_error.h"
#include "eval/protocol.h"
#include "io/manifest.h"
#include "io/model_file.h"
#include "reconstruct/one_euro.h"
#include "reconstruct/methods.h"
#include "util/error.h"
#include "util/stats.h"
#include "util/timer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>

namespace plcr {
namespace {

struct BenchArgs {
  std::string model_path;
  std::vector<std::string> data;
  std::string manifest;
  std::vector<std::string> roles = {"opt"};
  // plcr and the compared methods (reconstruct/methods.h).
  std::vector<std::string> methods = [] {
    std::vector<std::string> m = {"plcr"};
    for (const std::string& name : ComparedMethodNames())
      if (name != "ramakrishna_2cam") m.push_back(name);
    return m;
  }();
  int poses = 300;
  int repeats = 3;
  uint64_t seed = 1;
  std::string mode = "reconstruct";
  std::string method = "default";
  double noise_px = 2.0;
  int max_frames = 300;  // per trial, sequence mode
  // Sequence mode: extra variants, each "METHOD" reconstructed with the warm
  // start and smoothed (e.g. "default:warm_fallback=0.5").
  std::vector<std::string> warm_methods;
  bool all_variants = true;  // false: of the fixed variants only "cold + One Euro" (the reference)
  bool Check(std::string* error) const;
};

bool BenchArgs::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (poses < 1) return fail("--poses must be >= 1");
  if (repeats < 1) return fail("--repeats must be >= 1");
  ReconstructOptions options;
  std::string why;
  for (const std::string& m : methods)
    if (!ReconstructOptionsForMethod(m, &options, &why)) return fail("--methods: " + why);
  if (!ReconstructOptionsForMethod(method, &options, &why)) return fail("--method: " + why);
  for (const std::string& m : warm_methods)
    if (!ReconstructOptionsForMethod(m, &options, &why)) return fail("--warm-method: " + why);
  if (!(noise_px >= 0 && noise_px <= 1000))
    return fail(fmt::format("--noise must be in [0, 1000] pixels, got {}", noise_px));
  if (max_frames < 3)
    return fail(fmt::format("--max-frames must be >= 3 (a sequence of fewer is skipped), got {}", max_frames));
  return true;
}

double MeanAcceleration(const std::vector<JointPositions>& seq, const std::vector<char>& valid) {
  double sum = 0;
  int count = 0;
  for (size_t t = 1; t + 1 < seq.size(); ++t) {
    if (!valid[t - 1] || !valid[t] || !valid[t + 1]) continue;
    const JointPositions a = RootRelative(seq[t + 1]) - 2 * RootRelative(seq[t]) + RootRelative(seq[t - 1]);
    sum += a.colwise().norm().mean();
    ++count;
  }
  return count ? sum / count : 0.0;
}

DatasetSelection DatasetSelectionOf(const BenchArgs& args) {
  DatasetSelection selection;
  selection.roles = args.roles;
  return selection;
}

// A variant of the sequence mode: a method, warm or cold, smoothed or not.
struct SequenceVariant {
  std::string name;
  ReconstructOptions options;
  bool warm;
  bool smooth;
  OneEuroParameters p;
};

// The variants: cold, warm and smoothed (only the last with --all-variants
// off), then the --warm-method variants (warm start + smoothing).
std::vector<SequenceVariant> SequenceVariants(const BenchArgs& args) {
  ReconstructOptions base;
  std::string why;
  if (!ReconstructOptionsForMethod(args.method, &base, &why)) throw OptionError("--method", why);
  std::vector<SequenceVariant> variants = {
      {"cold", base, false, false, {}},
      {"warm", base, true, false, {}},
      {"warm + One Euro (1.0 Hz, beta 0.01)", base, true, true, {1.0, 0.01, 1.0}},
      {"warm + One Euro (3.0 Hz, beta 0.05)", base, true, true, {3.0, 0.05, 1.0}},
      {"cold + One Euro (3.0 Hz, beta 0.05)", base, false, true, {3.0, 0.05, 1.0}}};
  if (!args.all_variants) variants.erase(variants.begin(), variants.end() - 1);
  for (const std::string& spec : args.warm_methods) {
    ReconstructOptions o;
    if (!ReconstructOptionsForMethod(spec, &o, &why)) throw OptionError("--warm-method", why);
    variants.push_back({"warm " + spec + " + One Euro (3.0 Hz, beta 0.05)", o, true, true, {3.0, 0.05, 1.0}});
  }
  return variants;
}

// A variant's sums over the trials.
struct SequenceTally {
  int hits = 0, frames = 0, cold_searches = 0, anchor_changes = 0, anchor_pairs = 0;
  long pmp_runs = 0;
  double error_sum = 0, jitter_sum = 0, truth_jitter_sum = 0;
  std::vector<double> times;
};

// One held-out trial (trial t of the dataset) as a sequence under its fixed
// camera with 2D noise, reconstructed frame by frame as the variant says.
void BenchTrialSequence(const BenchArgs& args, const ReconstructionModel& model, const Dataset& dataset, size_t t,
                        const SequenceVariant& v, SequenceTally* tally) {
  const Eigen::Vector2d centre(320, 240);
  const auto& all = dataset.trials[t].clip.joints_in_world;
  const size_t n = std::min<size_t>(all.size(), static_cast<size_t>(args.max_frames));
  if (n < 3) return;
  WeakPerspectiveCamera camera =
      ProtocolCamera(args.seed, 1000 + static_cast<int>(t), 0, 300.0 / StandingHeight(model.model().skeleton));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t f = 0; f < n; ++f) mean += all[f].col(kWaist);
  camera.translation = centre - camera.Projection() * (mean / n);
  // The filter runs at the clip's pose rate (30 Hz for CMU, 10 Hz for Human3.6M).
  const double dt = dataset.trials[t].clip.frame_time > 0 ? dataset.trials[t].clip.frame_time : 1.0 / 30;
  std::mt19937_64 rng(args.seed * 7919 + t);
  std::normal_distribution<double> noise(0.0, args.noise_px);
  std::vector<JointPositions> estimate(n), truth(n);
  std::vector<char> valid(n, 0);
  std::array<OneEuroFilter, kPoseDim> filters;
  for (auto& f : filters) f = OneEuroFilter(v.p);
  WarmStart warm;
  bool have_warm = false;
  int previous_anchor = -1;
  for (size_t f = 0; f < n; ++f) {
    Observation o;
    o.keypoints_in_image = camera.Project(all[f]);
    for (int l = 0; l < kNumJoints; ++l) o.keypoints_in_image.col(l) += Eigen::Vector2d(noise(rng), noise(rng));
    ReconstructResult r;
    const double start = ThreadCpuSeconds();
    const bool ok = Reconstruct(v.options, model, o, &r, v.warm && have_warm ? &warm : nullptr);
    tally->times.push_back(1e6 * (ThreadCpuSeconds() - start));
    truth[f] = RootRelative(camera.rotation * (all[f].colwise() - all[f].col(kWaist)));
    ++tally->frames;
    tally->pmp_runs += r.pmp_runs;
    if (r.search != SearchKind::kWarm) ++tally->cold_searches;
    if (!ok) {
      have_warm = false;
      previous_anchor = -1;
      for (auto& fl : filters) fl.Reset();
      tally->error_sum += EvaluatePose(ToJointPositions(model.model().global_mean), all[f]).max_joint;
      continue;
    }
    if (previous_anchor >= 0) {
      ++tally->anchor_pairs;
      tally->anchor_changes += r.anchor_node != previous_anchor ? 1 : 0;
    }
    previous_anchor = r.anchor_node;
    have_warm = true;
    warm.anchor_node = r.anchor_node;
    warm.camera = r.camera;
    warm.score = r.score;
    JointPositions view = RootRelative(r.camera.rotation * r.joints_in_model);
    if (v.smooth)
      for (int i = 0; i < kPoseDim; ++i) view.data()[i] = filters[i].Filter(view.data()[i], dt);
    estimate[f] = view;
    valid[f] = 1;
    const PoseError e = EvaluatePose(view, truth[f]);
    tally->error_sum += e.max_joint;
    tally->hits += e.max_joint < 0.3 ? 1 : 0;
  }
  tally->jitter_sum += MeanAcceleration(estimate, valid) * n;
  tally->truth_jitter_sum += MeanAcceleration(truth, std::vector<char>(n, 1)) * n;
}

void PrintSequenceRow(const SequenceVariant& v, const SequenceTally& tally) {
  double time_sum = 0;
  for (double us : tally.times) time_sum += us;
  const double per = 1.0 / std::max(tally.frames, 1);
  std::printf("| %s | %.1f%% | %.3f | %.0f | %.0f | %.2f | %.2f | %.1f | %.1f%% | %.1f%% |\n", v.name.c_str(),
              100.0 * tally.hits * per, tally.error_sum * per, Quantile(tally.times, 0.5), time_sum * per,
              tally.jitter_sum * per, tally.truth_jitter_sum * per, static_cast<double>(tally.pmp_runs) * per,
              100.0 * tally.cold_searches * per, 100.0 * tally.anchor_changes / std::max(tally.anchor_pairs, 1));
  std::fflush(stdout);
}

// Sequence mode: held-out trials as sequences (at their pose rate) under one fixed camera
// each, with 2D noise; cold vs warm start vs One Euro smoothing, and the
// --warm-method variants (warm start + smoothing).
int RunSequenceBench(const BenchArgs& args, const ReconstructionModel& model, const Dataset& dataset) {
  const std::vector<SequenceVariant> variants = SequenceVariants(args);
  std::printf(
      "plcr bench --mode sequence: %zu held-out trials (%s), at most %d frames each, "
      "one camera per trial, 2D noise %.1f px, method %s, 1 thread (times: the thread's CPU time)\n\n",
      dataset.trials.size(), DatasetSelectionOf(args).Describe().c_str(), args.max_frames, args.noise_px,
      args.method.c_str());
  std::printf(
      "| variant | rec_rate | rec_error | median CPU us/frame | mean CPU us/frame | jitter (cm/frame^2) | truth jitter "
      "| PMP runs/frame | cold searches | anchor changes |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (const SequenceVariant& v : variants) {
    SequenceTally tally;
    for (size_t t = 0; t < dataset.trials.size(); ++t) BenchTrialSequence(args, model, dataset, t, v, &tally);
    PrintSequenceRow(v, tally);
  }
  return kExitOk;
}

int RunBench(const BenchArgs& args) {
  namespace fs = std::filesystem;
  // Every option before the model and the data are read.
  std::string why;
  if (!args.Check(&why)) throw OptionError("bench", why);
  std::vector<ReconstructOptions> options(args.methods.size());
  for (size_t m = 0; m < args.methods.size(); ++m) {
    std::string why;
    if (!ReconstructOptionsForMethod(args.methods[m], &options[m], &why)) throw OptionError("--methods", why);
  }
  const std::string model_path = ResolveModelPath(args.model_path);
  const ReconstructionModel model(ReadModel(model_path));
  const DatasetSelection selection = DatasetSelectionOf(args);
  const Dataset dataset = LoadDatasets(DatasetSources(args.data, args.manifest), selection);
  const std::string role = selection.Describe();
  if (args.mode == "sequence") return RunSequenceBench(args, model, dataset);
  std::vector<JointPositions> all;
  for (const DatasetTrial& t : dataset.trials)
    all.insert(all.end(), t.clip.joints_in_world.begin(), t.clip.joints_in_world.end());
  std::vector<JointPositions> poses;
  const int count = std::min<int>(args.poses, static_cast<int>(all.size()));
  for (int i = 0; i < count; ++i) poses.push_back(all[static_cast<size_t>(i) * all.size() / count]);
  const double scale = 300.0 / StandingHeight(model.model().skeleton);
  std::vector<Observation> observations(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    WeakPerspectiveCamera camera = ProtocolCamera(args.seed, 0, static_cast<int>(i), scale);
    camera.translation -= camera.Projection() * Eigen::Vector3d(poses[i].rowwise().mean());
    observations[i].keypoints_in_image = camera.Project(poses[i]);
  }
  std::printf("plcr bench: %zu held-out poses (%s) from %zu trials, model %s (%s), 1 thread, best of %d\n\n",
              poses.size(), role.c_str(), dataset.trials.size(), model_path.c_str(), ModelId(model.model()).c_str(),
              args.repeats);
  std::printf(
      "| method | median us | p95 us | rec_rate | rec_error | bases | inner iterations "
      "|\n|---|---|---|---|---|---|---|\n");
  for (size_t m = 0; m < args.methods.size(); ++m) {
    std::vector<double> best(poses.size(), 1e300);
    int hits = 0;
    double error_sum = 0, bases_sum = 0, iterations_sum = 0;
    for (int rep = 0; rep < args.repeats; ++rep)
      for (size_t i = 0; i < poses.size(); ++i) {
        ReconstructResult result;
        const auto start = std::chrono::steady_clock::now();
        const bool ok = Reconstruct(options[m], model, observations[i], &result);
        const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
        best[i] = std::min(best[i], us);
        if (rep == 0) {
          const PoseError e =
              EvaluatePose(ok ? result.joints_in_model : ToJointPositions(model.model().global_mean), poses[i]);
          hits += e.max_joint < 0.3 ? 1 : 0;
          error_sum += e.max_joint;
          bases_sum += static_cast<double>(result.selected_bases.size());
          iterations_sum += result.iterations;
        }
      }
    std::printf("| %s | %.0f | %.0f | %.1f%% | %.3f | %.1f | %.1f |\n", args.methods[m].c_str(), Quantile(best, 0.5),
                Quantile(best, 0.95), 100.0 * hits / poses.size(), error_sum / poses.size(), bases_sum / poses.size(),
                iterations_sum / poses.size());
  }
  return kExitOk;
}

}  // namespace

CommandRunner AddBenchCommand(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  AddModelOption(app, &args->model_path);
  app.add_option("--data", args->data, "held-out dataset: DIR or DIR:MANIFEST (as plcr train); repeatable")->required();
  app.add_option("--manifest", args->manifest,
                 "manifest.csv of a single --data; default: DATA/manifest.csv or DATA/../manifest.csv");
  app.add_option("--role", args->roles, "manifest roles of the held-out trials, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--methods", args->methods, "methods to time")->delimiter(',')->capture_default_str();
  app.add_option("--poses", args->poses, "poses to time (evenly spaced)")->capture_default_str();
  app.add_option("--repeats", args->repeats, "runs per pose; the fastest counts")->capture_default_str();
  app.add_option("--seed", args->seed, "seed of the cameras")->capture_default_str();
  app.add_option("--mode", args->mode,
                 "reconstruct: time per pose and method; sequence: cold vs warm start vs "
                 "smoothing on held-out sequences")
      ->check(CLI::IsMember({"reconstruct", "sequence"}))
      ->capture_default_str();
  app.add_option("--method", args->method, "sequence mode: the method")->capture_default_str();
  app.add_option("--noise", args->noise_px, "sequence mode: 2D noise std in pixels")->capture_default_str();
  app.add_option("--max-frames", args->max_frames, "sequence mode: frames per trial at most")->capture_default_str();
  app.add_option("--warm-method", args->warm_methods,
                 "sequence mode: also this method with the warm start and One Euro smoothing (3 Hz, 0.05); repeatable, "
                 "e.g. default:warm_fallback=0.5");
  AddYesNoOption(app, "--all-variants", &args->all_variants,
                 "sequence mode: every fixed variant (--no-all-variants: only cold + One Euro, the reference)");
  return [args] { return RunBench(*args); };
}

}  // namespace plcr
