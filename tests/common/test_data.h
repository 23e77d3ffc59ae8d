// Locating the real datasets of ../shared/data for tests.
#pragma once

#include <optional>
#include <string>

namespace cairn::test {

// The data folder: $CAIRN_DATA_DIR if set, else <source>/../shared/data (source from
// $CAIRN_SOURCE_DIR, then the configured source tree), else ../shared/data relative to the
// working directory; std::nullopt when none exists.
std::optional<std::string> DataDir();

// Full path of `relative` inside the data folder, or std::nullopt when it is absent.
std::optional<std::string> DataPath(const std::string& relative);

}  // namespace cairn::test

// Skips the current test with a clear message when `relative` is not in the data folder;
// otherwise declares `const std::string var` holding its full path.
#define CAIRN_REQUIRE_DATA(var, relative)                                                 \
  const auto var##_optional = ::cairn::test::DataPath(relative);                          \
  if (!var##_optional) {                                                                  \
    GTEST_SKIP() << "test data '" << (relative)                                           \
                 << "' not found: set CAIRN_DATA_DIR or place ../shared/data beside the " \
                    "source tree";                                                        \
  }                                                                                       \
  const std::string var = *var##_optional
