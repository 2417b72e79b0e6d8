#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "io/manifest.h"
#include "io/model_file.h"
#include "util/error.h"
#include "util/file.h"
#include "util/timer.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <unistd.h>

namespace plcr {

CommandRunner AddTrainCommand(CLI::App& app) {
  auto args = std::make_shared<TrainCommandArgs>();
  TrainOptions& o = args->options;
  app.add_option("--data", args->data,
                 "a dataset: DIR or DIR:MANIFEST (a folder of <trial>.bvh files or with a bvh/ subfolder; the "
                 "manifest defaults to DIR/manifest.csv or DIR/../manifest.csv), either with @HZ for the set's own "
                 "pose rate (its weight in a mix, e.g. DIR@10); repeat for several sets")
      ->required();
  app.add_option("--manifest", args->manifest, "manifest.csv of a single --data (category, role, subject, trial)");
  app.add_option("--out,-o", args->out, "model file to write")->capture_default_str();
  app.add_option("--role", args->selection.roles,
                 "train on the manifest rows with these roles, comma separated "
                 "(default: every role)")
      ->delimiter(',');
  app.add_option("--categories", args->selection.categories,
                 "train on these manifest categories, comma separated "
                 "(default: every category)")
      ->delimiter(',');
  AddPoseRateOptions(app, &args->selection.pose_rate, &args->selection.stride);
  app.add_option("--license", args->license,
                 "license text stored in the model (default: from the data: Human3.6M "
                 "trials make it research-only)");
  app.add_option("--name", args->name, "a name stored in the model (shown by plcr model info)");
  app.add_option("--branch-factor,-K", o.branch_factor, "children per inner node (paper: K)")->capture_default_str();
  app.add_option("--max-depth", o.max_depth, "deepest level of the tree (root = 0)")->capture_default_str();
  app.add_option("--min-node-size", o.min_node_size, "do not split nodes with fewer poses")->capture_default_str();
  app.add_option("--min-child-size", o.min_child_size, "refuse a split that makes a smaller child")
      ->capture_default_str();
  AddYesNoOption(app, "--use-subspace-count", &o.use_subspace_count,
                 "stop splitting when LRR's subspace-count estimate is < K");
  app.add_option("--subspace-tau", o.subspace_tau, "tau of the subspace-count estimate")->capture_default_str();
  app.add_option("--lrr-lambda", o.lrr.lambda, "LRR weight of the ||E||_2,1 term (data at unit mean column norm)")
      ->capture_default_str();
  app.add_option("--lrr-rho", o.lrr.rho, "LRR inexact-ALM penalty growth")->capture_default_str();
  app.add_option("--lrr-mu", o.lrr.mu_initial, "LRR initial penalty")->capture_default_str();
  app.add_option("--lrr-tolerance", o.lrr.tolerance, "LRR stop: max constraint residual")->capture_default_str();
  app.add_option("--lrr-max-iterations", o.lrr.max_iterations, "LRR iteration cap")->capture_default_str();
  app.add_option("--affinity-rank", o.affinity_rank, "leading singular directions of Z used in the affinity")
      ->capture_default_str();
  app.add_option("--kmeans-restarts", o.kmeans_restarts, "k-means++ restarts in spectral clustering")
      ->capture_default_str();
  app.add_option("--explained-variance", o.explained_variance, "PCs per node: enough to explain this share")
      ->capture_default_str();
  app.add_option("--max-bases", o.max_bases_per_node, "PCs per node: at most this many")->capture_default_str();
  AddYesNoOption(app, "--node-mean-column", &o.node_mean_column, "first block column = node mean - global mean");
  app.add_option("--category-explained-variance", o.category_explained_variance,
                 "per-action-class blocks (Ramakrishna baseline): PCs to explain this share")
      ->capture_default_str();
  app.add_option("--max-category-bases", o.max_bases_per_category, "per-action-class blocks: at most this many PCs")
      ->capture_default_str();
  AddBodyTrainingOptions(app, &o);
  app.add_option("--seed", o.seed, "seed of the k-means restarts")->capture_default_str();
  app.add_option("--threads", o.threads, "worker threads (0 = all cores)")->capture_default_str();
  AddYesNoOption(app, "--quiet,-q", &args->quiet, "no progress on stderr");
  return [args] { return RunTrain(*args); };
}

void AddPoseRateOptions(CLI::App& app, double* pose_rate, int* stride) {
  app.add_option("--pose-rate", *pose_rate,
                 "poses per second of motion kept from every file (Hz): a file at R Hz "
                 "keeps every round(R / rate)-th frame, a slower file every frame")
      ->capture_default_str();
  app.add_option("--stride", *stride,
                 "keep every N-th frame of every file instead of --pose-rate (0 = by the pose rate)")
      ->capture_default_str();
}

void AddBodyTrainingOptions(CLI::App& app, TrainOptions* options) {
  app.add_option("--proportion-jitter", options->proportion_jitter,
                 "training: give every pose a body of its own, "
                 "each body group's bones scaled by exp(N(0, J^2)) "
                 "(0 = off)")
      ->capture_default_str();
  AddYesNoOption(app, "--skeleton-per-rig", &options->skeleton_per_rig,
                 "training: normalize each rig's poses to its own mean skeleton (the blocks keep the bodies' "
                 "proportions)");
  AddYesNoOption(app, "--subtree-per-rig", &options->subtree_per_rig,
                 "training, with --skeleton-per-rig: the root's children are the rigs, each rig's poses clustered "
                 "in a subtree of their own");
}

std::vector<DatasetSource> DatasetSources(const std::vector<std::string>& data, const std::string& manifest) {
  std::vector<DatasetSource> sources;
  for (const std::string& d : data) sources.push_back(DatasetSource::Parse(d));
  if (!manifest.empty()) {
    if (sources.size() != 1 || !sources[0].manifest.empty())
      throw OptionError("--manifest", "goes with a single --data DIR; with several sets write --data DIR:MANIFEST");
    sources[0].manifest = manifest;
  }
  return sources;
}

std::string LicenseOfTrainingData(const Dataset& dataset) {
  bool h36m = false, other = false;
  for (const DatasetTrial& t : dataset.trials) (t.clip.rig == "h36m" ? h36m : other) = true;
  std::string license;
  if (h36m)
    license =
        "RESEARCH ONLY: trained on Human3.6M motion capture, whose license allows academic, non-commercial "
        "research use only; a model trained on it carries that restriction";
  if (other)
    license += std::string(h36m ? "; also " : "") +
               "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu, free for research and commercial use; "
               "the database was created with funding from NSF EIA-0196217) or other BVH data: see its terms";
  return license;
}

int RunTrain(const TrainCommandArgs& args) {
  namespace fs = std::filesystem;
  std::string why;
  if (!args.options.Check(&why)) throw OptionError("train", why);
  if (!args.selection.Check(&why)) throw OptionError("train", why);
  const std::vector<DatasetSource> sources = DatasetSources(args.data, args.manifest);
  // Fail on an unwritable output (a directory, a missing or read-only
  // folder) before the long work, not after.
  CheckOutputFile(args.out);

  const bool tty = !args.quiet && ::isatty(fileno(stderr));
  ProgressFn progress;
  if (!args.quiet)
    progress = [tty](const std::string& line) {
      std::fprintf(stderr, tty ? "\r\33[2Ktrain: %s" : "train: %s\n", line.c_str());
      std::fflush(stderr);
    };
  Timer timer;
  Dataset dataset = LoadDatasets(sources, args.selection, progress);
  const double load_seconds = timer.Seconds();
  if (tty) std::fputc('\n', stderr);
  std::vector<JointPositions> poses;
  std::vector<std::string> categories;
  poses.reserve(dataset.NumPoses());
  TrainingDataSummary data;
  data.stride = args.selection.stride;
  for (const DatasetTrial& t : dataset.trials) {
    poses.insert(poses.end(), t.clip.joints_in_world.begin(), t.clip.joints_in_world.end());
    categories.insert(categories.end(), t.clip.joints_in_world.size(), t.entry.category);
    data.poses_per_category[t.entry.category] += static_cast<int>(t.clip.joints_in_world.size());
    data.trials.push_back(t.entry.trial);
  }
  data.num_trials = static_cast<int>(dataset.trials.size());
  data.num_poses = static_cast<int>(poses.size());
  if (progress)
    progress(fmt::format("{} poses from {} trials in {:.1f} s; clustering", poses.size(), dataset.trials.size(),
                         load_seconds));
  if (tty) std::fputc('\n', stderr);
  TrainSummary summary;
  auto line_progress =
      progress ? ProgressFn([](const std::string& line) { std::fprintf(stderr, "train: %s\n", line.c_str()); })
               : ProgressFn();
  std::vector<int> body_groups;
  if (args.options.skeleton_per_rig) {
    std::vector<std::string> rigs;
    for (const DatasetTrial& t : dataset.trials)
      body_groups.insert(body_groups.end(), t.clip.joints_in_world.size(), RigGroup(t.clip.rig, &rigs));
  }
  PoseModel model = TrainModel(poses, args.options, &summary, line_progress, categories, body_groups);
  model.data = data;
  model.training_options["roles"] =
      args.selection.roles.empty() ? "" : fmt::format("{}", fmt::join(args.selection.roles, ","));
  model.training_options["categories"] =
      args.selection.categories.empty() ? "" : fmt::format("{}", fmt::join(args.selection.categories, ","));
  model.training_options["pose_rate"] = fmt::format("{}", args.selection.pose_rate);
  model.training_options["stride"] = std::to_string(args.selection.stride);
  std::vector<std::string> source_names;
  for (const DatasetSource& source : sources) {
    // The set's folder name ("cmu-bvh" for .../cmu-bvh/bvh), not the machine's path.
    fs::path dir = fs::path(source.data_dir).lexically_normal();
    if (dir.filename().empty()) dir = dir.parent_path();
    const std::string name = (dir.filename() == "bvh" ? dir.parent_path().filename() : dir.filename()).string();
    source_names.push_back(source.pose_rate > 0 ? fmt::format("{}@{}", name, source.pose_rate) : name);
  }
  model.metadata["sources"] = fmt::format("{}", fmt::join(source_names, " "));
  model.metadata["license"] = args.license.empty() ? LicenseOfTrainingData(dataset) : args.license;
  if (!args.name.empty()) model.metadata["name"] = args.name;
  WriteModel(model, args.out);
  const double total = timer.Seconds();

  std::printf("trained %s\n", args.out.c_str());
  std::printf("  data       %d poses from %d trials (%s)", data.num_poses, data.num_trials,
              args.selection.Describe().c_str());
  for (const auto& [category, count] : data.poses_per_category) std::printf(" %s %d", category.c_str(), count);
  std::printf("\n  tree       %d nodes, %d leaves, depth %d, %d bases\n", summary.num_nodes, summary.num_leaves,
              summary.depth, summary.num_bases);
  std::printf("  per depth ");
  for (size_t d = 0; d < summary.nodes_per_depth.size(); ++d)
    std::printf(" %zu:%d(%d leaves)", d, summary.nodes_per_depth[d], summary.leaves_per_depth[d]);
  std::printf("\n  leaves by  ");
  for (const auto& [reason, count] : summary.leaf_reasons)
    std::printf(" %s %d", std::string(Name(reason)).c_str(), count);
  std::printf("\n  lrr        max %d iterations, %d nodes not converged\n", summary.lrr_iterations_max,
              summary.lrr_not_converged);
  std::printf("  time       %.2f s total (read %.2f, cluster %.2f, blocks %.2f)\n", total, load_seconds,
              summary.cluster_seconds, summary.blocks_seconds);
  std::printf("  memory     peak %.1f MiB\n", static_cast<double>(PeakMemoryBytes()) / (1024.0 * 1024.0));
  std::printf("  model id   %s\n", ModelId(model).c_str());
  return kExitOk;
}

}  // namespace plcr
