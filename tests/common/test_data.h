// Locating the real datasets of ../shared/data for tests.
#pragma once

#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace cairn::test {

// The data folder: $CAIRN_DATA_DIR if set, else <source>/../shared/data (source from
// $CAIRN_SOURCE_DIR, then the configured source tree), else ../shared/data relative to the
// working directory; std::nullopt when none exists.
std::optional<std::string> DataDir();

// Full path of `relative` inside the data folder, or std::nullopt when it is absent.
std::optional<std::string> DataPath(const std::string& relative);

// True when $CAIRN_REQUIRE_TEST_DATA is "1": CI sets it where ../shared/data is present, so that
// missing data (or a model the build should have made) fails the test instead of skipping it.
bool TestDataRequired();

// "test data '<relative>' not found: ..." (what a skip or failure for missing data says).
std::string MissingDataMessage(const std::string& relative);

}  // namespace cairn::test

// Like GTEST_SKIP() (stream the reason into it), but a fatal failure when TestDataRequired():
//   if (!found) CAIRN_SKIP_OR_FAIL() << "model " << path << " missing";
// For missing inputs only (data, generated models, ONNX Runtime); in a test body or SetUp().
#define CAIRN_SKIP_OR_FAIL()                                                               \
  return GTEST_MESSAGE_(::cairn::test::TestDataRequired()                                  \
                            ? "Failed (CAIRN_REQUIRE_TEST_DATA=1: inputs must be present)" \
                            : "Skipped",                                                   \
                        ::cairn::test::TestDataRequired()                                  \
                            ? ::testing::TestPartResult::kFatalFailure                     \
                            : ::testing::TestPartResult::kSkip)

// Skips (or, under CAIRN_REQUIRE_TEST_DATA=1, fails) the current test with a clear message when
// `relative` is not in the data folder; otherwise declares `const std::string& var` holding its
// full path. (`var` is a name being declared: it cannot be parenthesised.)
#define CAIRN_REQUIRE_DATA(var, relative)                                                   \
  const auto var##_optional = ::cairn::test::DataPath(relative);                            \
  if (!var##_optional) CAIRN_SKIP_OR_FAIL() << ::cairn::test::MissingDataMessage(relative); \
  const std::string& var = *var##_optional  // NOLINT(bugprone-macro-parentheses)
