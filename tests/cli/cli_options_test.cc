// One way to say a thing (cli/cli_options.h): every yes/no option is a flag
// (--NAME, --no-NAME, --NAME=BOOL), the old spellings give the options the
// new ones give, with one warning per run, and the choices are checked by
// the parser, naming the option and the choices.
#include "cli/cli_options.h"
#include "cli/commands.h"
#include "pipeline/fingerprint.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

namespace plcr {
namespace {

std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// The options plcr video runs with for these arguments (the keypoints and --out given).
VideoOptions VideoOptionsOf(const std::string& arguments) {
  VideoOptions options;
  const std::string why = ParseVideoCommandLine(Words("-k k.json --out o " + arguments), &options);
  EXPECT_EQ(why, "") << arguments;
  return options;
}

// What a run's outputs depend on (the fingerprint's text), and the yes/no options outside it.
std::string Described(const VideoOptions& o) {
  return VideoOptionsText(o) + "follow=" + std::to_string(o.follow) + " write_bvh=" + std::to_string(o.write_bvh);
}

TEST(CliOptions, OldVideoSpellingsGiveTheOptionsOfTheNewOnes) {
  const struct {
    const char* old_spelling;
    const char* new_spelling;
  } cases[] = {
      {"--smooth false", "--no-smooth"},
      {"--smooth 0 --track-body yes", "--no-smooth --track-body"},
      {"--smooth=off", "--no-smooth"},
      {"--perspective false --ground OFF", "--no-perspective --no-ground"},
      {"--ground true --perspective on", "--ground --perspective"},
      {"--cold", "--no-warm-start"},
      {"--cold --warm-start", "--no-warm-start"},  // --cold overrode --warm-start wherever it stood
      {"--warm-start=false", "--no-warm-start"},
      {"--cold=false", ""},
      {"--no-video=true --no-bvh=1", "--no-video --no-bvh"},
      {"--follow=false --report=no", ""},
  };
  for (const auto& c : cases) {
    const VideoOptions old_options = VideoOptionsOf(c.old_spelling), new_options = VideoOptionsOf(c.new_spelling);
    EXPECT_EQ(Described(old_options), Described(new_options)) << c.old_spelling << " vs " << c.new_spelling;
  }
  // And they are not the defaults (the comparison can fail).
  EXPECT_NE(Described(VideoOptionsOf("--no-smooth")), Described(VideoOptionsOf("")));
  EXPECT_FALSE(VideoOptionsOf("--smooth false").smoothing);
  EXPECT_FALSE(VideoOptionsOf("--cold --warm-start").warm_start);
  EXPECT_TRUE(VideoOptionsOf("--no-smooth --smooth").smoothing);  // the last one counts
}

TEST(CliOptions, RewritingNamesEachOldSpellingOnceAndLeavesTheRestAlone) {
  const RewrittenArguments r = RewriteOldSpellings(
      "video", Words("--smooth false -k x --smooth=no --smooth 1 --cold --threads 2 --cold --ground -- --smooth no"));
  EXPECT_EQ(r.arguments, Words("--smooth=false -k x --smooth=no --smooth=1 --threads 2 --ground --no-warm-start -- "
                               "--smooth no"));
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_EQ(r.warnings[0], "'--smooth false' is the old spelling of --no-smooth");
  EXPECT_EQ(r.warnings[1], "'--cold' is the old spelling of --no-warm-start");
  // Another command's options of the same name, and the new spellings, are not rewritten.
  EXPECT_EQ(RewriteOldSpellings("lift", Words("--smooth false")).arguments, Words("--smooth false"));
  EXPECT_TRUE(RewriteOldSpellings("video", Words("--no-smooth --track-body --ground=false")).warnings.empty());
  // A negative number is a value (refused as a yes/no value), an option is not.
  EXPECT_EQ(RewriteOldSpellings("video", Words("--ground -1")).arguments, Words("--ground=-1"));
  EXPECT_EQ(RewriteOldSpellings("video", Words("--ground -q")).arguments, Words("--ground -q"));
}

// Each old spelling's option is one its command has (as a yes/no flag), so the table cannot name a gone option.
TEST(CliOptions, EveryOldSpellingIsAFlagOfItsCommand) {
  const std::pair<const char*, CommandRunner (*)(CLI::App&)> commands[] = {
      {"video", AddVideoCommand}, {"train", AddTrainCommand}, {"eval", AddEvalCommand}, {"bench", AddBenchCommand}};
  for (const OldSpelling& s : OldSpellings()) {
    CLI::App app;
    bool found = false;
    for (const auto& [name, add] : commands)
      if (std::string(name) == s.command) {
        add(app);
        found = true;
      }
    ASSERT_TRUE(found) << s.command;
    const std::string now = *s.now ? s.now : s.old_name;
    const CLI::Option* option = app.get_option_no_throw(now);
    ASSERT_NE(option, nullptr) << s.command << " " << now;
    EXPECT_EQ(option->get_expected_max(), 0) << now << ": a flag";
    if (*s.now) {
      EXPECT_EQ(app.get_option_no_throw(s.old_name), nullptr) << s.old_name << ": only through the rewrite";
      continue;
    }
    // --NAME VALUE, rewritten, gives what --NAME / --no-NAME give.
    bool value = false;
    CLI::App one;
    AddYesNoOption(one, s.old_name, &value, "");
    for (const char* word : {"true", "false"}) {
      std::vector<std::string> arguments = RewriteOldSpellings(s.command, {s.old_name, word}).arguments;
      std::reverse(arguments.begin(), arguments.end());
      one.parse(arguments);
      EXPECT_EQ(value, std::string(word) == "true") << s.old_name << " " << word;
      one.clear();
    }
  }
}

// Through the executable: old spellings work, each warned about once, on stderr as "plcr: warning:".
TEST(CliOptions, AnOldSpellingWarnsOncePerRun) {
  test::TempDir dir;
  const std::string sample = std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30/openpose";
  const test::CommandResult r = test::RunPlcr("video -q --threads 1 --no-video -k " + sample + " --out " + (dir / "o") +
                                              " --smooth false --smooth no --cold --cold");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto count = [&r](const std::string& part) {
    int n = 0;
    for (size_t at = r.output.find(part); at != std::string::npos; at = r.output.find(part, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("plcr: warning: '--smooth false' is the old spelling of --no-smooth"), 1) << r.output;
  EXPECT_EQ(count("plcr: warning: '--cold' is the old spelling of --no-warm-start"), 1) << r.output;
  EXPECT_EQ(count("warning"), 2) << r.output;
  const test::CommandResult quiet =
      test::RunPlcr("video -q --threads 1 --no-video --no-smooth -k " + sample + " --out " + (dir / "n"));
  EXPECT_EQ(quiet.exit_code, 0) << quiet.output;
  EXPECT_EQ(quiet.output.find("warning"), std::string::npos) << quiet.output;
}

TEST(CliOptions, ChoicesAreCheckedNamingTheOptionAndTheChoices) {
  const struct {
    const char* arguments;
    const char* message;
  } cases[] = {
      {"--csv-layout tall", "--csv-layout: tall not in {long,wide}"},
      {"--frame sideways", "--frame: sideways not in {world,camera,view}"},
      {"--panel top", "--panel: top not in {inset,side}"},
      {"--format json", "--format: json not in {auto,openpose,"},
      {"--keypoint-layout coco99", "--keypoint-layout: coco99 not in {auto,body25,"},
      {"--smooth=2", "--smooth: expected true or false (or 1, 0, yes, no, on, off), got '2'"},
  };
  for (const auto& c : cases) {
    VideoOptions options;
    const std::string why = ParseVideoCommandLine(Words(std::string("-k k.json --out o ") + c.arguments), &options);
    EXPECT_NE(why.find(c.message), std::string::npos) << c.arguments << ": " << why;
  }
  EXPECT_EQ(NameList("auto, body25, coco18"), (std::vector<std::string>{"auto", "body25", "coco18"}));
}

}  // namespace
}  // namespace plcr
