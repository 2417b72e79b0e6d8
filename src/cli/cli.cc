#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/option_names.h"
#include "util/error.h"

#include <fmt/format.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace plcr {

std::string ModelOptionHelp() {
  return "a bundled model's name (default, wide-research; the bundled one even when a file or folder of that name "
         "is in the working folder) or a model file: a path, holding a '/' or ending in .plcr (./default for a "
         "file named default); default: default";
}

CLI::Validator BoolValue() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        std::string lower = value;
        for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        for (const char* ok : {"true", "false", "1", "0", "yes", "no", "on", "off"})
          if (lower == ok) return "";
        return "expected true or false (or 1, 0, yes, no, on, off), got '" + value + "'";
      },
      "BOOL");
}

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ValidationError& e) {  // a value our checks refuse (BoolValue): a bad option value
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
