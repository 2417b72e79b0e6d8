// Tests of the manifest.csv reader.
#include "io/manifest.h"

#include "util/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <initializer_list>
#include <string>

#include "../common/expect_error.h"
#include "../common/test_util.h"

namespace plcr {
namespace {

void ExpectError(const std::string& text, std::initializer_list<std::string> parts) {
  test::ExpectError([&] { ParseManifest(text, "m.csv"); }, parts, text);
}

TEST(Manifest, RealFile) {
  const std::string path = test::SharedPath("data/cmu-bvh/manifest.csv");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not found: " << path;
  const std::vector<ManifestEntry> entries = ReadManifest(path);
  ASSERT_EQ(entries.size(), 57u);
  EXPECT_EQ(std::count_if(entries.begin(), entries.end(), [](const ManifestEntry& e) { return e.role == "main"; }), 42);
  EXPECT_EQ(std::count_if(entries.begin(), entries.end(), [](const ManifestEntry& e) { return e.role == "opt"; }), 15);
  EXPECT_EQ(entries[0].category, "walking");
  EXPECT_EQ(entries[0].role, "main");
  EXPECT_EQ(entries[0].subject, "02");
  EXPECT_EQ(entries[0].trial, "02_01");
  EXPECT_EQ(entries[0].line, 2);
  EXPECT_EQ(entries.back().trial, "01_14");
  EXPECT_EQ(entries.back().line, 58);
  for (const ManifestEntry& e : entries) {
    EXPECT_TRUE(e.category == "walking" || e.category == "running" || e.category == "jumping" ||
                e.category == "boxing" || e.category == "climbing")
        << e.category;
    EXPECT_EQ(e.trial.substr(0, 2), e.subject) << e.trial;
  }
}

TEST(Manifest, QuotesOrderExtraColumnsCrlfBlankLinesAndTrimming) {
  const std::string text =
      "\xEF\xBB\xBF"                                              // UTF-8 byte order mark
      "trial, notes ,Subject,role,category\r\n"                   // 1: any order, any case
      "02_01,\"walk, then stop\",02,main,walking\r\n"             // 2: comma in quotes
      "\r\n"                                                      // 3: blank
      "  09_01 ,\"say \"\"hi\"\"\", 09 ,opt, running\r\n"         // 4: "" escape, spaces
      "   \n"                                                     // 5: blank
      "\"13_11\",\"two\r\nlines\",\"13\",\"main\",\"jumping\"\n"  // 6-7: line break in quotes
      "14_33,,14,main,climbing";                                  // 8: empty extra, no newline
  const std::vector<ManifestEntry> e = ParseManifest(text, "m.csv");
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0].trial, "02_01");
  EXPECT_EQ(e[0].subject, "02");
  EXPECT_EQ(e[0].role, "main");
  EXPECT_EQ(e[0].category, "walking");
  EXPECT_EQ(e[0].line, 2);
  EXPECT_EQ(e[1].trial, "09_01");
  EXPECT_EQ(e[1].subject, "09");
  EXPECT_EQ(e[1].role, "opt");
  EXPECT_EQ(e[1].category, "running");
  EXPECT_EQ(e[1].line, 4);
  EXPECT_EQ(e[2].trial, "13_11");
  EXPECT_EQ(e[2].category, "jumping");
  EXPECT_EQ(e[2].line, 6);
  EXPECT_EQ(e[3].trial, "14_33");
  EXPECT_EQ(e[3].line, 8);
}

TEST(Manifest, HeaderOnlyGivesNoEntries) {
  EXPECT_TRUE(ParseManifest("category,role,subject,trial\n", "m.csv").empty());
}

TEST(Manifest, Errors) {
  ExpectError("", {"m.csv", "expected a header row", "empty"});
  ExpectError("\n\n", {"m.csv", "expected a header row"});
  ExpectError("category,role,subjekt,trial\nwalking,main,02,02_01\n", {"m.csv:1:", "missing 'subject'"});
  ExpectError("\ncategory,trial\nwalking,02_01\n", {"m.csv:2:", "missing 'role', 'subject'"});
  ExpectError("category,role,subject,trial,trial\n", {"m.csv:1:", "one column 'trial'"});
  // A row with the wrong field count (an unquoted comma in the description).
  ExpectError(
      "category,role,subject,trial,description\nwalking,main,02,02_01,walk\n"
      "walking,main,02,02_02,walk, slowly\n",
      {"m.csv:3:", "expected 5 fields (as in the header), got 6"});
  ExpectError("category,role,subject,trial\r\nwalking,main,02,02_01\r\nwalking,main,02\r\n",
              {"m.csv:3:", "expected 4 fields", "got 3"});
  ExpectError("category,role,subject,trial\nwalking,main,02,02_01\nwalking,main,  ,02_02\n",
              {"m.csv:3:", "expected a value in column 'subject'"});
  ExpectError("category,role,subject,trial\nwalking,main,02,\"02_01\n", {"m.csv:2:", "closing '\"'"});
  ExpectError("category,role,subject,trial\nwalking,main,\"02\"x,02_01\n", {"m.csv:2:", "expected ','"});
}

TEST(Manifest, MissingFile) {
  try {
    ReadManifest("/nonexistent/manifest.csv");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/manifest.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace plcr
