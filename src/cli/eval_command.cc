#include "cli/commands.h"

#include "cli/exit_codes.h"
#include "eval/figures.h"
#include "eval/protocol.h"
#include "eval/sequence.h"
#include "eval/shard.h"
#include "io/dataset.h"
#include "io/manifest.h"
#include "reconstruct/methods.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <unistd.h>

namespace plcr {

struct EvalCommandArgs {
  std::vector<std::string> data, test_data;
  std::string manifest;
  std::vector<std::string> roles, test_roles, categories, test_categories;
  std::string json_path;
  std::string markdown_path;
  std::string shard;               // "I/N"
  std::vector<std::string> merge;  // shard JSON files
  EvalOptions options;
  bool noise_given = false;  // --noise on the command line (the sequence protocol's default is 0,0.05)
  bool quiet = false;
};

namespace {

// "I/N" -> options.shard_index, shard_count.
void ParseShard(const std::string& text, EvalOptions* o) {
  const size_t slash = text.find('/');
  size_t a = 0, b = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument(text);
    o->shard_index = std::stoi(text.substr(0, slash), &a);
    o->shard_count = std::stoi(text.substr(slash + 1), &b);
  } catch (const std::exception&) {
    throw OptionError("--shard", fmt::format("expected I/N (e.g. 0/4), got '{}'", text));
  }
  if (a != slash || b != text.size() - slash - 1)
    throw OptionError("--shard", fmt::format("expected I/N (e.g. 0/4), got '{}'", text));
}

// --markdown F.md: the tables, their figures beside it (F-rate.svg, F-noise.svg) and references to them.
void WriteMarkdownWithFigures(const std::string& path, const std::string& markdown,
                              const std::vector<EvalFigure>& figures) {
  for (const EvalFigure& f : figures) WriteFileAtomically(EvalFigurePath(path, f.suffix), f.svg);
  WriteFileAtomically(path, markdown + EvalFigureReferences(figures, path));
}

int RunMerge(const EvalCommandArgs& args) {
  for (const std::string& path : {args.json_path, args.markdown_path})
    if (!path.empty()) CheckOutputFile(path);
  std::vector<nlohmann::json> shards;
  for (const std::string& path : args.merge) {
    try {
      shards.push_back(nlohmann::json::parse(ReadFileToString(path)));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path, std::string("not JSON: ") + e.what());
    }
  }
  const MergedEval merged = MergeShards(shards, args.merge);
  const std::string markdown = FormatMarkdown(merged.report);
  std::fputs(markdown.c_str(), stdout);
  if (!args.json_path.empty()) WriteFileAtomically(args.json_path, merged.ToJson().dump(2) + "\n");
  if (!args.markdown_path.empty()) WriteMarkdownWithFigures(args.markdown_path, markdown, EvalFigures(merged.report));
  return kExitOk;
}

int RunEval(EvalCommandArgs args) {
  if (!args.merge.empty()) return RunMerge(args);
  if (args.data.empty()) throw OptionError("--data", "required (or --merge SHARD.json...)");
  if (!args.shard.empty()) ParseShard(args.shard, &args.options);
  const bool sequence = args.options.protocol == "sequence";
  if (sequence && !args.shard.empty())
    throw OptionError("--shard", "the sequence protocol is not sharded (run it whole)");
  if (sequence && !args.noise_given) args.options.noise = {0, 0.05};
  std::string why;
  if (!args.options.Check(&why)) throw OptionError("eval", why);
  for (const std::string& path : {args.json_path, args.markdown_path})
    if (!path.empty()) CheckOutputFile(path);
  if (!args.json_path.empty() && !args.markdown_path.empty() && SamePath(args.json_path, args.markdown_path))
    throw OptionError("--markdown",
                      fmt::format("{} is also the --json file: one would overwrite the other", args.markdown_path));
  EvalProgress progress;
  if (!args.quiet) progress = [](const std::string& line) { std::fprintf(stderr, "eval: %s\n", line.c_str()); };
  const EvalOptions& o = args.options;
  const bool paper = o.protocol == "paper";
  if (paper && !args.test_data.empty())
    throw OptionError("--test-data",
                      "the paper protocol tests on its own --data (the CMU main set); use "
                      "--protocol loso or cross for another test set");
  if (!paper && args.test_data.empty())
    throw OptionError("--test-data", "--protocol " + o.protocol + " needs the set to test on");
  DatasetSelection selection;
  selection.pose_rate = o.pose_rate;
  selection.stride = o.stride;
  selection.roles = paper && args.roles.empty() ? std::vector<std::string>{"main"} : args.roles;
  selection.categories = args.categories;
  const Dataset train = LoadDatasets(DatasetSources(args.data, args.manifest), selection);
  DatasetSelection test_selection = selection;
  test_selection.roles = args.test_roles;
  test_selection.categories = args.test_categories;
  const Dataset test = paper ? Dataset{} : LoadDatasets(DatasetSources(args.test_data, ""), test_selection);
  if (progress)
    progress(fmt::format("protocol {}: training sets {} poses from {} trials ({}){}; methods {}", o.protocol,
                         train.NumPoses(), train.trials.size(), selection.Describe(),
                         paper ? std::string()
                               : fmt::format("; test set {} poses from {} trials ({})", test.NumPoses(),
                                             test.trials.size(), test_selection.Describe()),
                         sequence ? (o.methods.empty() ? std::string("default") : o.methods.front())
                                  : fmt::format("{}", fmt::join(o.EffectiveMethods(), ", "))));
  std::string markdown;
  nlohmann::json json;
  std::vector<EvalFigure> figures;  // the sequence protocol's tables have none
  if (sequence) {
    const SequenceReport report = RunSequenceEvaluation(train, test, args.options, progress);
    markdown = FormatMarkdown(report);
    json = ToJson(report);
  } else {
    const EvalReport report = RunEvaluation(train, paper ? train : test, args.options, progress);
    markdown = FormatMarkdown(report);
    json = args.shard.empty() ? ToJson(report) : ShardToJson(report);
    figures = EvalFigures(report);
  }
  std::fputs(markdown.c_str(), stdout);
  if (!args.json_path.empty()) WriteFileAtomically(args.json_path, json.dump(2) + "\n");
  if (!args.markdown_path.empty()) WriteMarkdownWithFigures(args.markdown_path, markdown, figures);
  return kExitOk;
}

}  // namespace

CommandRunner AddEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalCommandArgs>();
  EvalOptions& o = args->options;
  app.add_option("--protocol", o.protocol,
                 "paper: the paper's rounds on the CMU main set (Tables 2-5); loso: one "
                 "round per subject of --test-data, its trials of every set out of "
                 "training (a category of one subject: --folds folds of its trials); "
                 "cross: train on --data, test on --test-data; sequence: loso's rounds, the test trials as "
                 "clips of consecutive frames through one camera each, reconstructed as plcr video does (warm start, "
                 "One Euro, one body) against independent frames: rate, mm, acceleration error, depth-order flips")
      ->capture_default_str();
  app.add_option("--clip-frames", o.clip_frames, "sequence: frames per clip (at the pose rate)")->capture_default_str();
  app.add_option("--clips-per-trial", o.clips_per_trial, "sequence: clips per test trial at most, evenly spaced")
      ->capture_default_str();
  app.add_option("--data", args->data,
                 "training set: DIR or DIR:MANIFEST (as plcr train); repeatable; the paper "
                 "protocol also tests on it (required but with --merge)");
  app.add_option("--manifest", args->manifest,
                 "manifest.csv of a single --data; default: DATA/manifest.csv or DATA/../manifest.csv");
  app.add_option("--test-data", args->test_data,
                 "loso, cross, sequence: the set tested on, DIR or DIR:MANIFEST; repeatable");
  app.add_option("--role", args->roles,
                 "training sets' manifest roles, comma separated (default: main for the "
                 "paper protocol, every role otherwise)")
      ->delimiter(',');
  app.add_option("--categories", args->categories, "training sets' categories, comma separated (default: all)")
      ->delimiter(',');
  app.add_option("--test-role", args->test_roles, "test set's manifest roles (default: all)")->delimiter(',');
  app.add_option("--test-categories", args->test_categories, "test set's categories (default: all)")->delimiter(',');
  app.add_option("--folds", o.folds, "loso: folds of the trials of a category with a single subject")
      ->capture_default_str();
  AddPoseRateOptions(app, &o.pose_rate, &o.stride);
  app.add_option("--seed", o.seed, "seed of the random cameras and the noise")->capture_default_str();
  app.add_option("--methods", o.methods,
                 "methods, comma separated (default: plcr_lambda_<v> per --lambdas, " +
                     JoinMethodNames(ComparedMethodRows()) + ")")
      ->delimiter(',');
  app.add_option("--lambdas", o.lambdas, "locality weights of the plcr_lambda_<v> rows")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--noise", o.noise, "2D noise levels k (std = k x bounding-box width; sequence: default 0,0.05)")
      ->delimiter(',')
      ->capture_default_str()
      ->each([args](const std::string&) { args->noise_given = true; });
  app.add_option("--noise-methods", o.noise_methods,
                 "methods run at every noise level (default: " + JoinMethodNames(NoiseMethodNames()) + ")")
      ->delimiter(',');
  app.add_option("--max-poses-per-round", o.max_poses_per_round,
                 "evenly spaced subset of each round's test poses "
                 "(0 = all), for quick checks")
      ->capture_default_str();
  AddYesNoOption(app, "--skeleton-floor", &o.skeleton_floor,
                 "also report skeleton_floor: the truth at the model's bone "
                 "lengths (the error of a perfect pose of the model's body)");
  AddYesNoOption(app, "--test-at-model-skeleton", &o.test_at_model_skeleton,
                 "diagnostic: test every pose on the model's "
                 "body (its bone lengths) instead of its own");
  AddYesNoOption(app, "--oracle", &o.oracle,
                 "also report <method>/oracle: per pose the best of the method's PMP runs by "
                 "the true 3D error (how much the choice among runs loses)");
  // How each round's model is trained (as plcr train's options of the same names).
  app.add_option("--branch-factor,-K", o.train.branch_factor, "training: children per inner node")
      ->capture_default_str();
  app.add_option("--max-depth", o.train.max_depth, "training: deepest level of the tree (root = 0)")
      ->capture_default_str();
  app.add_option("--min-node-size", o.train.min_node_size, "training: do not split nodes with fewer poses")
      ->capture_default_str();
  app.add_option("--min-child-size", o.train.min_child_size, "training: refuse a split that makes a smaller child")
      ->capture_default_str();
  app.add_option("--explained-variance", o.train.explained_variance,
                 "training: PCs per node, enough to explain this share")
      ->capture_default_str();
  app.add_option("--max-bases", o.train.max_bases_per_node, "training: PCs per node, at most this many")
      ->capture_default_str();
  AddBodyTrainingOptions(app, &o.train);
  app.add_option("--threads", o.threads, "worker threads (0 = all cores)")->capture_default_str();
  app.add_option("--json", args->json_path,
                 "also write the figures as JSON (its rounds: docs/results.md, section \"The paper's protocol: the "
                 "full tables\")");
  app.add_option(
      "--markdown", args->markdown_path,
      "also write the tables to this file F.md, and their figures beside it (F-rate.svg: the rate per "
      "category; with --noise F-noise.svg: per noise level; none for --protocol sequence), referenced from it");
  app.add_option("--shard", args->shard,
                 "I/N: run only the rounds r with r % N == I (e.g. one Slurm array task "
                 "each); --json then also keeps the exact sums for --merge");
  app.add_option("--merge", args->merge,
                 "the --json files of shards 0..N-1 of one run: print (and --json, "
                 "--markdown) the tables of the whole protocol, as an unsharded run but for "
                 "the timings; no --data needed")
      ->expected(1, -1);
  AddYesNoOption(app, "--quiet,-q", &args->quiet, "no progress on stderr");
  return [args] { return RunEval(*args); };
}

}  // namespace plcr
