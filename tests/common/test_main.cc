// main() of every Cairn test executable (instead of gtest_main): each test process gets its own
// temporary folder under the build tree, <build>/test_tmp/<pid>, as $TMPDIR and $TEST_TMPDIR, so
// that std::filesystem::temp_directory_path() and ::testing::TempDir() never collide between
// cases run in parallel (CTest runs each case as a process) or between build trees, and nothing
// is written into the source tree or a shared /tmp. The folder is removed when every test
// passed and kept (for inspection) otherwise. $CAIRN_TEST_CACHE_DIR (<build>/test_tmp/cache,
// unless set) holds what several processes of one executable may share.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(CAIRN_TEST_TMP_ROOT) / std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(dir, ec);  // a stale folder of an earlier process with the same id
  fs::create_directories(dir, ec);
  if (!ec) {
    ::setenv("TMPDIR", dir.c_str(), 1);
    ::setenv("TEST_TMPDIR", (dir.string() + "/").c_str(), 1);
  }
  // Results that the cases of one executable share (tests/system/rendered_sequence.h).
  const fs::path cache = fs::path(CAIRN_TEST_TMP_ROOT) / "cache";
  if (fs::create_directories(cache, ec); !ec) ::setenv("CAIRN_TEST_CACHE_DIR", cache.c_str(), 0);
  ::testing::InitGoogleTest(&argc, argv);
  const int status = RUN_ALL_TESTS();
  if (status == 0) fs::remove_all(dir, ec);
  return status;
}
