// plcr bench: single-thread reconstruction time per method on held-out CMU
// poses (the manifest's `opt` trials, which the bundled model was not trained
// on), under the eval protocol's cameras.
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "eval/metrics.h"
#include "eval/protocol.h"
#include "io/manifest.h"
#include "io/model_file.h"
#include "util/error.h"
#include "util/timer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace plcr {
namespace {

struct BenchArgs {
  std::string model_path;
  std::string data_dir;
  std::string manifest;
  std::string role = "opt";
  std::vector<std::string> methods = {"plcr", "sparse", "ramakrishna", "sparse_prior", "sparse_multi", "plcr_prior", "plcr_multi"};
  int poses = 300;
  int repeats = 3;
  uint64_t seed = 1;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

int RunBench(const BenchArgs& args) {
  namespace fs = std::filesystem;
  if (args.poses < 1) throw OptionError("--poses", "must be >= 1");
  if (args.repeats < 1) throw OptionError("--repeats", "must be >= 1");
  std::vector<ReconstructOptions> options(args.methods.size());
  for (size_t m = 0; m < args.methods.size(); ++m)
    if (!ReconstructOptionsForMethod(args.methods[m], &options[m]))
      throw OptionError("--methods", "unknown method '" + args.methods[m] + "'");
  const std::string model_path = args.model_path.empty() ? DefaultModelPath() : args.model_path;
  const ReconstructionModel model(ReadModel(model_path));
  std::string manifest = args.manifest;
  if (manifest.empty()) manifest = (fs::path(args.data_dir) / ".." / "manifest.csv").string();
  const Dataset dataset = LoadDataset(args.data_dir, ReadManifest(manifest), args.role, 4);
  std::vector<JointPositions> all;
  for (const DatasetTrial& t : dataset.trials) all.insert(all.end(), t.clip.joints_in_world.begin(), t.clip.joints_in_world.end());
  std::vector<JointPositions> poses;
  const int count = std::min<int>(args.poses, static_cast<int>(all.size()));
  for (int i = 0; i < count; ++i) poses.push_back(all[static_cast<size_t>(i) * all.size() / count]);
  const double scale = 300.0 / 155.0;
  std::vector<Observation> observations(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    WeakPerspectiveCamera camera = ProtocolCamera(args.seed, 0, static_cast<int>(i), scale);
    camera.translation -= camera.Projection() * Eigen::Vector3d(poses[i].rowwise().mean());
    observations[i].keypoints_in_image = camera.Project(poses[i]);
  }
  std::printf("plcr bench: %zu held-out poses (role %s, stride 4) from %zu trials, model %s (%s), 1 thread, best of %d\n\n",
              poses.size(), args.role.c_str(), dataset.trials.size(), model_path.c_str(), ModelId(model.model()).c_str(),
              args.repeats);
  std::printf("| method | median us | p95 us | rec_rate | rec_error |\n|---|---|---|---|---|\n");
  for (size_t m = 0; m < args.methods.size(); ++m) {
    std::vector<double> best(poses.size(), 1e300);
    int hits = 0;
    double error_sum = 0;
    for (int rep = 0; rep < args.repeats; ++rep)
      for (size_t i = 0; i < poses.size(); ++i) {
        ReconstructResult result;
        const auto start = std::chrono::steady_clock::now();
        const bool ok = Reconstruct(options[m], model, observations[i], &result);
        const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
        best[i] = std::min(best[i], us);
        if (rep == 0) {
          const PoseError e = EvaluatePose(ok ? result.joints_in_model : ToJointPositions(model.model().global_mean), poses[i]);
          hits += e.max_joint < 0.3 ? 1 : 0;
          error_sum += e.max_joint;
        }
      }
    std::printf("| %s | %.0f | %.0f | %.1f%% | %.3f |\n", args.methods[m].c_str(), Quantile(best, 0.5), Quantile(best, 0.95),
                100.0 * hits / poses.size(), error_sum / poses.size());
  }
  return kExitOk;
}

}  // namespace

CommandRunner AddBenchCommand(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  app.add_option("--model", args->model_path, "model file (default: the bundled model)");
  app.add_option("--data", args->data_dir, "folder with <trial>.bvh files")->required();
  app.add_option("--manifest", args->manifest, "manifest.csv (default: DATA/../manifest.csv)");
  app.add_option("--role", args->role, "manifest role of the held-out trials")->capture_default_str();
  app.add_option("--methods", args->methods, "methods to time")->delimiter(',')->capture_default_str();
  app.add_option("--poses", args->poses, "poses to time (evenly spaced)")->capture_default_str();
  app.add_option("--repeats", args->repeats, "runs per pose; the fastest counts")->capture_default_str();
  app.add_option("--seed", args->seed, "seed of the cameras")->capture_default_str();
  return [args] { return RunBench(*args); };
}

}  // namespace plcr
