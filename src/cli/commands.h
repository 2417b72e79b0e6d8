// One function per subcommand, callable from tests; main.cc only dispatches.
#pragma once

#include "model/train.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace plcr {

// A subcommand: registers its options on `app`, returns the function to run.
using CommandRunner = std::function<int()>;
CommandRunner AddTrainCommand(CLI::App& app);
CommandRunner AddModelCommand(CLI::App& app);
CommandRunner AddEvalCommand(CLI::App& app);
CommandRunner AddBenchCommand(CLI::App& app);
CommandRunner AddLiftCommand(CLI::App& app);
CommandRunner AddVideoCommand(CLI::App& app);
CommandRunner AddSynthCommand(CLI::App& app);

struct TrainCommandArgs {
  std::string data_dir;
  std::string manifest;
  std::string out = "model.plcr";
  TrainOptions options;
  bool quiet = false;
};
int RunTrain(const TrainCommandArgs& args);

// Prints `plcr model info` to stdout.
int RunModelInfo(const std::string& path);
std::string DescribeModel(const PoseModel& model, const std::string& path);

// Runs the whole CLI on argv; returns the exit code (exceptions mapped).
int RunCli(int argc, char** argv);

}  // namespace plcr
