// The layers name options by their fields (util/option_names.h); the CLI's
// table (cli/option_names.h) says what each is called on the command line.
// Here: no layer spells a flag, every field a layer names is in the table,
// every flag of the table is one plcr accepts, and a message through the
// executable reads with the flag.
#include "cli/option_names.h"
#include "util/option_names.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace plcr {
namespace {

namespace fs = std::filesystem;

// The layers below the CLI (the batch runner writes child command lines: exempt).
const char* const kLayerFolders[] = {"src/util", "src/skeleton", "src/tracking", "src/model", "src/reconstruct",
                                     "src/io",   "src/video",    "src/eval",     "pipeline"};

// Each source file of the layers, with its text.
std::map<std::string, std::string> LayerSources() {
  std::map<std::string, std::string> sources;
  for (const char* folder : kLayerFolders)
    for (const auto& e : fs::recursive_directory_iterator(std::string(PLCR_SOURCE_DIR) + "/" + folder)) {
      const std::string ext = e.path().extension().string();
      if (ext == ".cc" || ext == ".h") sources[e.path().string()] = test::ReadFile(e.path().string());
    }
  return sources;
}

// A string literal holding a flag (--name), outside comments.
TEST(OptionNames, NoLayerSpellsAFlag) {
  const std::regex flag_in_literal("\"[^\"\\n]*--[a-z][a-z-]*[^\"\\n]*\"");
  int files = 0;
  for (const auto& [path, text] : LayerSources()) {
    ++files;
    std::istringstream lines(text);
    int number = 0;
    for (std::string line; std::getline(lines, line);) {
      ++number;
      const std::string code = line.substr(0, line.find("//"));
      EXPECT_FALSE(std::regex_search(code, flag_in_literal))
          << path << ":" << number << ": a flag name in a layer: name the field with OptionName()\n"
          << line;
    }
  }
  EXPECT_GT(files, 50);
}

TEST(OptionNames, EveryFieldTheLayersNameIsOnTheCommandLine) {
  std::set<std::string> named;
  for (const auto& [field, flag] : CommandLineOptionNames())
    EXPECT_TRUE(named.insert(std::string(field)).second) << field;
  const std::regex use("OptionName\\(\"([a-z_.]+)\"\\)");
  // Fields only a program sets (no flag): named by the field itself.
  const std::set<std::string> library_only = {"tracking.max_cost", "tracking.min_common_joints",
                                              "tracking.stitch_max_cost", "tracking.max_live_tracks"};
  std::set<std::string> used;
  for (const auto& [path, text] : LayerSources())
    for (std::sregex_iterator it(text.begin(), text.end(), use), end; it != end; ++it) {
      const std::string field = (*it)[1];
      used.insert(field);
      if (!library_only.count(field)) {
        EXPECT_TRUE(named.count(field)) << path << ": " << field << " has no flag";
      }
    }
  EXPECT_GT(used.size(), 40u);
  for (const std::string& field : named) EXPECT_TRUE(used.count(field)) << field << ": named but no layer uses it";
}

TEST(OptionNames, EveryFlagOfTheTableIsOnePlcrTakes) {
  std::string help;
  for (const char* command : {"video", "eval", "mapping", "lift", "batch", "train", "synth", "bench"})
    help += test::RunPlcr(std::string(command) + " --help").output;
  for (const auto& [field, flag] : CommandLineOptionNames())
    EXPECT_NE(help.find(std::string(flag) + " "), std::string::npos) << field << " -> " << flag;
}

TEST(OptionNames, ALayersMessageReadsAsTyped) {
  EXPECT_EQ(OptionName("video.no_such_field"), "video.no_such_field");
  // Through the executable: VideoOptions::Check's message with the flags.
  const auto r = test::RunPlcr("video -k - --out /tmp/plcr-option-names-never-made --no-video < /dev/null");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("a keypoint stream (--keypoints - or --follow) without --video needs --canvas WxH"),
            std::string::npos)
      << r.output;
  NameOptionsAsOnTheCommandLine();
  EXPECT_EQ(OptionName("world.fov_deg"), "--fov-deg");
}

}  // namespace
}  // namespace plcr
