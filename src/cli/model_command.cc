#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "io/model_file.h"

#include <fmt/format.h>

#include <cstdio>
#include <map>
#include <memory>

namespace plcr {

CommandRunner AddModelCommand(CLI::App& app) {
  app.require_subcommand(1);
  auto path = std::make_shared<std::string>();
  CLI::App* info = app.add_subcommand("info", "print a model's tree, blocks, options and training data");
  info->add_option("file", *path, ModelOptionHelp());
  return [path] { return RunModelInfo(ResolveModelPath(*path, "model info")); };
}

std::string DescribeModel(const PoseModel& model, const std::string& path) {
  std::string s;
  s += fmt::format("model      {}\n", path);
  if (auto it = model.metadata.find("name"); it != model.metadata.end())
    s += fmt::format("name       {}\n", it->second);
  const auto license = model.metadata.find("license");
  s += fmt::format("license    {}\n",
                   license != model.metadata.end() ? license->second : "not recorded (a format version 1 model)");
  if (auto it = model.metadata.find("sources"); it != model.metadata.end())
    s += fmt::format("sources    {}\n", it->second);
  s += fmt::format("id         {} (format version {})\n", ModelId(model), kModelFormatVersion);
  s += fmt::format("tree       {} nodes, {} leaves, depth {}, {} bases in all\n", model.NumNodes(), model.NumLeaves(),
                   model.Depth(), model.NumBases());
  const int depth = model.Depth();
  std::vector<int> nodes(depth + 1), leaves(depth + 1), poses(depth + 1), bases(depth + 1);
  std::map<int, int> block_sizes;
  std::map<std::string, int> reasons;
  for (int i = 0; i < model.NumNodes(); ++i) {
    const PoseTreeNode& n = model.nodes[i];
    ++nodes[n.depth];
    poses[n.depth] += n.num_poses;
    bases[n.depth] += static_cast<int>(model.blocks[i].bases.cols());
    if (n.children.empty()) {
      ++leaves[n.depth];
      ++reasons[std::string(Name(n.leaf_reason))];
    }
    ++block_sizes[static_cast<int>(model.blocks[i].bases.cols())];
  }
  s += "depth      nodes  leaves  poses   bases\n";
  for (int d = 0; d <= depth; ++d)
    s += fmt::format("  {:<8} {:>5}  {:>6}  {:>6}  {:>5}\n", d, nodes[d], leaves[d], poses[d], bases[d]);
  s += "block size";
  for (const auto& [size, count] : block_sizes) s += fmt::format(" {}x{}", count, size);
  s += " (count x columns, incl. the node-mean column)\n";
  s += "leaves by ";
  for (const auto& [reason, count] : reasons) s += fmt::format(" {} {}", reason.empty() ? "?" : reason, count);
  s += "\n";
  const auto rate = model.training_options.find("pose_rate");
  s += fmt::format("data       {} poses from {} trials, {}\n", model.data.num_poses, model.data.num_trials,
                   model.data.stride > 0 || rate == model.training_options.end()
                       ? fmt::format("stride {}", model.data.stride)
                       : fmt::format("{} poses per second of motion", rate->second));
  for (const auto& [category, count] : model.data.poses_per_category)
    s += fmt::format("  {:<10} {}\n", category, count);
  s += "categories ";
  for (const CategoryBlock& c : model.category_blocks)
    s += fmt::format(" {} ({} poses, {} bases)", c.category, c.num_poses, c.block.bases.cols());
  s += " (per-class blocks of the Ramakrishna baseline)\n";
  s += "bones (cm)";
  for (const Bone& b : Bones())
    s += fmt::format(" {}-{} {:.1f}", JointName(b.parent), JointName(b.child),
                     model.skeleton.mean_bone_length()[b.child - 1]);
  s += "\noptions\n";
  for (const auto& [key, value] : model.training_options) s += fmt::format("  {:<20} {}\n", key, value);
  return s;
}

int RunModelInfo(const std::string& path) {
  const PoseModel model = ReadModel(path);
  std::fputs(DescribeModel(model, path).c_str(), stdout);
  return kExitOk;
}

}  // namespace plcr
