#include "util/text.h"

#include <gtest/gtest.h>

namespace plcr {
namespace {

TEST(Text, PluralPutsTheNounInTheRightNumber) {
  EXPECT_EQ(Plural(1, "track"), "1 track");
  EXPECT_EQ(Plural(0, "track"), "0 tracks");
  EXPECT_EQ(Plural(2, "failed frame"), "2 failed frames");
  EXPECT_EQ(Plural(3, "person", "people"), "3 people");
  EXPECT_EQ(Plural(1, "person", "people"), "1 person");
}

TEST(Text, FormatFixedNeverPrintsMinusZero) {
  EXPECT_EQ(FormatFixed(-0.0, 4), "0.0000");
  EXPECT_EQ(FormatFixed(-0.00004, 4), "0.0000");
  EXPECT_EQ(FormatFixed(-0.00005001, 4), "-0.0001");
  EXPECT_EQ(FormatFixed(-2.5, 1), "-2.5");
  EXPECT_EQ(FormatFixed(0.125, 2), "0.12");  // as fmt's {:.2f}: round half to even of the binary value
  EXPECT_EQ(FormatFixed(-0.0, 0), "0");
}

TEST(Text, EscapeMarkupLeavesNoMarkupCharacter) {
  EXPECT_EQ(EscapeMarkup(R"(a<b & "c" 'd'>)"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
  EXPECT_EQ(EscapeMarkup("plain text"), "plain text");
  EXPECT_EQ(EscapeMarkup("&amp;"), "&amp;amp;");  // already escaped text is escaped again
}

}  // namespace
}  // namespace plcr
