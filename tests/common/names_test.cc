// Names that become paths and CSV fields (common/names.h).
#include "uavpursuit/common/names.h"

#include <gtest/gtest.h>

#include <string>

namespace uavpursuit {
namespace {

TEST(NameProblemTest, PlainUtf8NamesPassAndPathsQuotesCommasAndBrokenBytesDoNot) {
  for (const std::string ok : {"3v1_fan", "hard_8v3", "fan x1.5", "Überflug", "追击", "a-b+c(d)"})
    EXPECT_EQ(NameProblem(ok), "") << ok;
  EXPECT_NE(NameProblem("fan x1.5", /*spaces=*/false), "");
  EXPECT_EQ(NameProblem("fan_x1.5", /*spaces=*/false), "");
  for (const std::string bad : {"", ".", "..", "../x", "a/b", "a\\b", "a,b", "a\"b", "a\tb", "a\nb", "a\x7f"})
    EXPECT_NE(NameProblem(bad), "") << bad;
  // Not UTF-8: a stray continuation byte, a cut sequence, an overlong '/', a surrogate, past U+10FFFF.
  for (const std::string bad : {"a\xff", "a\x80", "a\xc3", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xe2\x82"})
    EXPECT_EQ(NameProblem(bad), "must be UTF-8 text") << bad.size();
  EXPECT_EQ(NameProblem("\xe2\x82\xac"), "");  // the euro sign
  // Controls beyond ASCII: NEL (U+0085), the line separator (U+2028), a right-to-left override (U+202E).
  for (const std::string bad : {"a\xc2\x85" "b", "a\xe2\x80\xa8" "b", "a\xe2\x80\xae" "b", " lead", "trail ", "  "})
    EXPECT_NE(NameProblem(bad), "") << bad;
}

}  // namespace
}  // namespace uavpursuit
