#include "common/test_data.h"

#include <cstdlib>
#include <filesystem>
#include <vector>

namespace cairn::test {

std::optional<std::string> DataDir() {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("CAIRN_DATA_DIR"); env != nullptr && *env != '\0') {
    candidates.emplace_back(env);
  }
  if (const char* src = std::getenv("CAIRN_SOURCE_DIR"); src != nullptr && *src != '\0') {
    candidates.push_back(fs::path(src) / ".." / "shared" / "data");
  }
#ifdef CAIRN_CONFIGURED_SOURCE_DIR
  // So that a test binary run by hand (outside CTest) finds the data too.
  candidates.push_back(fs::path(CAIRN_CONFIGURED_SOURCE_DIR) / ".." / "shared" / "data");
#endif
  candidates.emplace_back(fs::path("..") / "shared" / "data");
  for (const fs::path& p : candidates) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) return fs::canonical(p, ec).string();
  }
  return std::nullopt;
}

std::optional<std::string> DataPath(const std::string& relative) {
  const auto dir = DataDir();
  if (!dir) return std::nullopt;
  const std::filesystem::path p = std::filesystem::path(*dir) / relative;
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) return std::nullopt;
  return p.string();
}

bool TestDataRequired() {
  const char* env = std::getenv("CAIRN_REQUIRE_TEST_DATA");
  return env != nullptr && std::string(env) == "1";
}

std::string MissingDataMessage(const std::string& relative) {
  return "test data '" + relative +
         "' not found: set CAIRN_DATA_DIR or place ../shared/data beside the source tree";
}

}  // namespace cairn::test
