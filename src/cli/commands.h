// One function per subcommand, callable from tests; main.cc only dispatches.
#pragma once

#include "cli/cli_options.h"
#include "io/dataset.h"
#include "model/train.h"
#include "pipeline/video_options.h"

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
CommandRunner AddMappingCommand(CLI::App& app);
CommandRunner AddBatchCommand(CLI::App& app);

// Checks a plcr video argument list as `plcr video` would before it starts (its
// parser, then its options' Check()): "" = fine, else the message it would print.
std::string CheckVideoCommandLine(const std::vector<std::string>& arguments);
// The same, and the options it would run with into *options (when "").
std::string ParseVideoCommandLine(const std::vector<std::string>& arguments, VideoOptions* options);

struct TrainCommandArgs {
  std::vector<std::string> data;  // DIR or DIR:MANIFEST, one per set
  std::string manifest;           // the manifest of a single --data DIR
  std::string out = "model.plcr";
  DatasetSelection selection;
  std::string license;  // "" = from the data (Human3.6M: research only; CMU: free)
  std::string name;
  TrainOptions options;
  bool quiet = false;
};
// --pose-rate and --stride (io/dataset.h's DatasetSelection), for train, eval and bench alike.
void AddPoseRateOptions(CLI::App& app, double* pose_rate, int* stride);
// The body-proportion training options (--proportion-jitter, --skeleton-per-rig).
void AddBodyTrainingOptions(CLI::App& app, TrainOptions* options);

// The datasets of --data (and --manifest with a single --data).
std::vector<DatasetSource> DatasetSources(const std::vector<std::string>& data, const std::string& manifest);
// The license a model trained on these trials carries.
std::string LicenseOfTrainingData(const Dataset& dataset);
int RunTrain(const TrainCommandArgs& args);

// Prints `plcr model info` to stdout.
int RunModelInfo(const std::string& path);
std::string DescribeModel(const PoseModel& model, const std::string& path);

// Runs the whole CLI on argv; returns the exit code (exceptions mapped).
int RunCli(int argc, char** argv);

}  // namespace plcr
