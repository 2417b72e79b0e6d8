#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/option_names.h"
#include "util/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace plcr {

int RunCli(int argc, char** argv) {
  NameOptionsAsOnTheCommandLine();  // the layers' messages name options as typed here
  CLI::App app{"plcr: 3D human pose from 2D keypoints (Pose Locality Constrained Representation, Fan et al. 2014)",
               "plcr"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("plcr ") + PLCR_VERSION);
  app.footer("Run 'plcr <command> --help' for a command's options. Exit codes: README, section 'Exit codes'.");
  std::vector<std::pair<CLI::App*, CommandRunner>> commands;
  auto add = [&](CommandRunner (*make)(CLI::App&), const char* name, const char* description) {
    CLI::App* sub = app.add_subcommand(name, description);
    commands.emplace_back(sub, make(*sub));
    sub->footer(sub->get_footer().empty() ? kYesNoOptionsHelp : sub->get_footer() + "\n" + kYesNoOptionsHelp);
  };
  add(AddVideoCommand, "video", "keypoint tracks (+ video) to an overlay video, 3D trajectories (CSV) and BVH");
  add(AddBatchCommand, "batch", "many clips: plcr video on each, N at a time or as a Slurm array job, resumable");
  add(AddTrainCommand, "train", "train a model (pose tree + block dictionary) from BVH motion capture");
  add(AddModelCommand, "model", "inspect a model file");
  add(AddLiftCommand, "lift", "2D keypoints (long CSV) to 3D poses, one per frame and track");
  add(AddSynthCommand, "synth", "make a sample clip with ground truth from a BVH trial");
  add(AddBenchCommand, "bench", "single-thread reconstruction time per method on held-out poses");
  add(AddMappingCommand, "mapping", "learn where a detector's keypoints sit relative to the model's joints");
  add(AddEvalCommand, "eval", "the paper's evaluation protocol on CMU mocap: Tables 2-5 and Fig. 3a");
  std::vector<std::string> arguments(argv + std::min(argc, 1), argv + argc);
  for (size_t i = 0; i < arguments.size(); ++i) {
    if (arguments[i].rfind('-', 0) == 0) continue;  // --help, --version
    RewrittenArguments rewritten = RewriteOldSpellings(
        arguments[i],
        std::vector<std::string>(arguments.begin() + static_cast<std::ptrdiff_t>(i) + 1, arguments.end()));
    for (const std::string& warning : rewritten.warnings) PrintWarning(warning);
    arguments.resize(i + 1);
    arguments.insert(arguments.end(), rewritten.arguments.begin(), rewritten.arguments.end());
    break;
  }
  std::reverse(arguments.begin(), arguments.end());  // CLI11 parses from the back
  try {
    app.parse(arguments);
  } catch (const CLI::ValidationError& e) {  // a value our checks refuse (BoolValue, IsMember): a bad option value
    std::fprintf(stderr, "plcr: error: %s\n", e.what());
    return kExitBadOption;
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& [sub, run] : commands)
      if (sub->parsed()) return run();
  } catch (const OutputError& e) {
    std::fprintf(stderr, "plcr: error: %s\n", e.what());
    return kExitOutputError;
  } catch (const OptionError& e) {
    std::fprintf(stderr, "plcr: error: %s\n", e.what());
    return kExitBadOption;
  } catch (const InputError& e) {
    std::fprintf(stderr, "plcr: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "plcr: error: out of memory\n");
    return kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plcr: error: %s\n", e.what());
    return kExitFailure;
  }
  return kExitFailure;
}

}  // namespace plcr
