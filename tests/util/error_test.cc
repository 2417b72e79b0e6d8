#include "util/error.h"

#include <gtest/gtest.h>

namespace plcr {
namespace {

TEST(PrintableText, KeepsPrintableAsciiTabAndWellFormedUtf8) {
  EXPECT_EQ(PrintableText("a b\tc"), "a b\tc");
  EXPECT_EQ(PrintableText("Gebärden 手話 \xf0\x9f\x98\x80"), "Gebärden 手話 \xf0\x9f\x98\x80");
}

TEST(PrintableText, EscapesControlsAndInvalidUtf8ByteByByte) {
  EXPECT_EQ(PrintableText(std::string("a\nb\rc\x1b[31m\x7f", 11)), "a\\x0ab\\x0dc\\x1b[31m\\x7f");
  EXPECT_EQ(PrintableText(std::string("\0z", 2)), "\\x00z");
  EXPECT_EQ(PrintableText("\xff\xfe"), "\\xff\\xfe");                    // never UTF-8
  EXPECT_EQ(PrintableText("\xc3"), "\\xc3");                             // cut sequence
  EXPECT_EQ(PrintableText("\xc3(x"), "\\xc3(x");                         // bad continuation
  EXPECT_EQ(PrintableText("\xc0\xaf"), "\\xc0\\xaf");                    // overlong '/'
  EXPECT_EQ(PrintableText("\xed\xa0\x80"), "\\xed\\xa0\\x80");           // a surrogate
  EXPECT_EQ(PrintableText("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // beyond U+10FFFF
  EXPECT_EQ(PrintableText("\xc2\x85"), "\\xc2\\x85");                    // C1 control NEL
}

TEST(InputError, TheMessageIsPrintableButWhereKeepsTheBytes) {
  const InputError e("f\xff.json", "last read: '\xff\x01'");
  EXPECT_STREQ(e.what(), "f\\xff.json: last read: '\\xff\\x01'");
  EXPECT_EQ(e.where(), "f\xff.json");
}

}  // namespace
}  // namespace plcr
