// core/parse_error.h: the location prefix and its parts.
#include "cairn/core/parse_error.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace cairn::core {
namespace {

TEST(ParseErrorTest, MessageStartsWithFileAndLine) {
  const ParseError e("run.yaml", 12, "tracker.min_inliers: expected an integer, found 'x'");
  EXPECT_STREQ(e.what(), "run.yaml:12: tracker.min_inliers: expected an integer, found 'x'");
  EXPECT_EQ(e.file(), "run.yaml");
  EXPECT_EQ(e.line(), 12u);
}

TEST(ParseErrorTest, LineZeroConcernsTheWholeFile) {
  const ParseError e("missing.txt", 0, "cannot open for reading");
  EXPECT_STREQ(e.what(), "missing.txt: cannot open for reading");
  EXPECT_EQ(ParseError::Location("a.csv", 0), "a.csv");
  EXPECT_EQ(ParseError::Location("a.csv", 3), "a.csv:3");
}

TEST(ParseErrorTest, IsARuntimeError) {
  try {
    throw ParseError("f", 1, "x");
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "f:1: x");
  }
}

}  // namespace
}  // namespace cairn::core
