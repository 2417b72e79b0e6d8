// The one CSV reader (util/csv.h) of the manifest and the keypoint CSV.
#include "util/csv.h"
#include "util/error.h"
#include "../common/expect_error.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace plcr {
namespace {

std::vector<CsvRecord> ReadAll(const std::string& text) {
  CsvReader reader(text, "t.csv");
  std::vector<CsvRecord> records;
  CsvRecord r;
  while (reader.Next(&r)) records.push_back(r);
  return records;
}

TEST(Csv, QuotesTrimmingBlankLinesAndLineNumbers) {
  const std::string text =
      "\xEF\xBB\xBF"
      "a, b ,c\r\n"
      "\n"
      "   \r\n"
      "\"x, y\",\"say \"\"hi\"\"\", plain \n"
      "\"two\nlines\",2,3\n"
      ",,\n";
  const std::vector<CsvRecord> r = ReadAll(text);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0].fields, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(r[0].line, 1);
  EXPECT_EQ(r[1].fields, (std::vector<std::string>{"x, y", "say \"hi\"", "plain"}));
  EXPECT_EQ(r[1].line, 4);
  EXPECT_EQ(r[2].fields, (std::vector<std::string>{"two\nlines", "2", "3"}));
  EXPECT_EQ(r[2].line, 5);
  EXPECT_EQ(r[3].fields, (std::vector<std::string>{"", "", ""}));
  EXPECT_EQ(r[3].line, 7);
  EXPECT_TRUE(ReadAll("").empty());
  EXPECT_TRUE(ReadAll("\n \n\t\n").empty());
}

TEST(Csv, ErrorsNameFileAndLine) {
  test::ExpectError([] { ReadAll("a,b\n\"open,c\n"); }, {"t.csv:2", "closing '\"'"});
  test::ExpectError([] { ReadAll("a,b\n\"q\"x,c\n"); }, {"t.csv:2", "after a closing '\"', got 'x'"});
}

}  // namespace
}  // namespace plcr

namespace plcr {
namespace {

TEST(Csv, CommentLinesAreSkippedOnlyWhenAsked) {
  const std::string text = "a,b\n# it's \"a comment, with a quote\n  # indented\nc,\"# not a comment\"\n";
  CsvReader with(text, "t.csv", /*skip_comment_lines=*/true);
  CsvRecord r;
  ASSERT_TRUE(with.Next(&r));
  EXPECT_EQ(r.fields, (std::vector<std::string>{"a", "b"}));
  ASSERT_TRUE(with.Next(&r));
  EXPECT_EQ(r.fields, (std::vector<std::string>{"c", "# not a comment"}));
  EXPECT_EQ(r.line, 4);
  EXPECT_FALSE(with.Next(&r));
  CsvReader without("a\n# x\n", "t.csv");
  ASSERT_TRUE(without.Next(&r));
  ASSERT_TRUE(without.Next(&r));
  EXPECT_EQ(r.fields, (std::vector<std::string>{"# x"}));
}

// CsvField (the writer's quoting, batch_summary.csv) is read back as it was written.
TEST(Csv, AFieldWrittenIsReadBack) {
  const std::vector<std::string> fields = {"plain", "a,b", "say \"hi\"", "two\nlines", "", "\"", ",", "x\"\"y"};
  std::string line;
  for (const std::string& f : fields) line += (line.empty() ? "" : ",") + CsvField(f);
  EXPECT_EQ(CsvField("plain"), "plain");
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  const std::vector<CsvRecord> records = ReadAll(line + "\nnext\n");
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].fields, fields);
  EXPECT_EQ(records[1].line, 3);  // the quoted line break counted
}

}  // namespace
}  // namespace plcr
