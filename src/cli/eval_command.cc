#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "eval/protocol.h"
#include "io/manifest.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <unistd.h>

namespace plcr {

struct EvalCommandArgs {
  std::string data_dir;
  std::string manifest;
  std::string json_path;
  std::string markdown_path;
  EvalOptions options;
  bool quiet = false;
};

namespace {


int RunEval(const EvalCommandArgs& args) {
  std::string why;
  if (!args.options.Check(&why)) throw OptionError("eval", why);
  for (const std::string& path : {args.json_path, args.markdown_path}) {
    if (path.empty()) continue;
    const auto dir = std::filesystem::absolute(path).parent_path();
    if (!std::filesystem::is_directory(dir) || ::access(dir.c_str(), W_OK) != 0)
      throw OutputError(path, "its folder does not exist or is not writable");
  }
  const std::vector<ManifestEntry> manifest = ReadManifest(FindManifest(args.data_dir, args.manifest));
  EvalProgress progress;
  if (!args.quiet) progress = [](const std::string& line) { std::fprintf(stderr, "eval: %s\n", line.c_str()); };
  const Dataset dataset = LoadDataset(args.data_dir, manifest, "main", args.options.stride);
  if (progress)
    progress(fmt::format("{} poses from {} main trials; methods {}", dataset.NumPoses(), dataset.trials.size(),
                         fmt::format("{}", fmt::join(args.options.EffectiveMethods(), ", "))));
  const EvalReport report = RunEvaluation(dataset, args.options, progress);
  const std::string markdown = FormatMarkdown(report);
  std::fputs(markdown.c_str(), stdout);
  if (!args.json_path.empty()) WriteFileAtomically(args.json_path, ToJson(report).dump(2) + "\n");
  if (!args.markdown_path.empty()) WriteFileAtomically(args.markdown_path, markdown);
  return kExitOk;
}

}  // namespace

CommandRunner AddEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalCommandArgs>();
  EvalOptions& o = args->options;
  app.add_option("--data", args->data_dir, "folder with <trial>.bvh files (or a bvh/ subfolder)")->required();
  app.add_option("--manifest", args->manifest, "manifest.csv; default: DATA/manifest.csv or DATA/../manifest.csv");
  app.add_option("--stride", o.stride, "keep every N-th frame of the 120 fps data")->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the random cameras and the noise")->capture_default_str();
  app.add_option("--methods", o.methods, "methods, comma separated (default: plcr_lambda_<v> per --lambdas, sparse, "
                                         "ramakrishna, ramakrishna_2cam, sparse_prior, sparse_multi, plcr_prior, plcr_multi, sparse_hybrid, default)")
      ->delimiter(',');
  app.add_option("--lambdas", o.lambdas, "locality weights of the plcr_lambda_<v> rows")->delimiter(',')->capture_default_str();
  app.add_option("--noise", o.noise, "2D noise levels k (std = k x bounding-box width)")->delimiter(',')->capture_default_str();
  app.add_option("--noise-methods", o.noise_methods, "methods run at every noise level (default: default, "
                                                     "sparse_hybrid, ramakrishna)")
      ->delimiter(',');
  app.add_option("--max-poses-per-round", o.max_poses_per_round, "evenly spaced subset of each round's test poses "
                                                                 "(0 = all), for quick checks")
      ->capture_default_str();
  app.add_flag("--oracle", o.oracle, "also report <method>/oracle: per pose the best of the method's PMP runs by "
                                     "the true 3D error (how much the choice among runs loses)");
  // How each round's model is trained (as plcr train's options of the same names).
  app.add_option("--branch-factor,-K", o.train.branch_factor, "training: children per inner node")->capture_default_str();
  app.add_option("--max-depth", o.train.max_depth, "training: deepest level of the tree (root = 0)")->capture_default_str();
  app.add_option("--min-node-size", o.train.min_node_size, "training: do not split nodes with fewer poses")
      ->capture_default_str();
  app.add_option("--min-child-size", o.train.min_child_size, "training: refuse a split that makes a smaller child")
      ->capture_default_str();
  app.add_option("--explained-variance", o.train.explained_variance, "training: PCs per node, enough to explain this share")
      ->capture_default_str();
  app.add_option("--max-bases", o.train.max_bases_per_node, "training: PCs per node, at most this many")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "worker threads (0 = all cores)")->capture_default_str();
  app.add_option("--json", args->json_path, "also write the figures as JSON (README 'eval JSON')");
  app.add_option("--markdown", args->markdown_path, "also write the tables to this file");
  app.add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  return [args] { return RunEval(*args); };
}

}  // namespace plcr
