// io::OutputFile: outputs are whole or absent; write errors name the file and leave no partial
// file behind.
#include "cairn/io/output_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "cairn/io/trajectory_io.h"

namespace cairn::io {
namespace {

namespace fs = std::filesystem;

class OutputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("cairn_output_file_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string Read(const fs::path& path) {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  // Only `expected` in the folder (no temporary file left).
  void ExpectOnly(const std::string& expected) const {
    int n = 0;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      EXPECT_EQ(entry.path().filename().string(), expected);
      ++n;
    }
    EXPECT_EQ(n, expected.empty() ? 0 : 1);
  }

  fs::path dir_;
};

TEST_F(OutputFileTest, CommitWritesTheWholeFile) {
  WriteFileAtomically((dir_ / "a.txt").string(), "line 1\nline 2\n");
  EXPECT_EQ(Read(dir_ / "a.txt"), "line 1\nline 2\n");
  ExpectOnly("a.txt");
}

TEST_F(OutputFileTest, AnUncommittedFileLeavesTheEarlierContent) {
  WriteFileAtomically((dir_ / "a.txt").string(), "old\n");
  {
    OutputFile file((dir_ / "a.txt").string());
    file.Write("new, but the writer fails before committing\n");
  }
  EXPECT_EQ(Read(dir_ / "a.txt"), "old\n");
  ExpectOnly("a.txt");
}

TEST_F(OutputFileTest, AFailedRenameNamesThePathAndRemovesTheTemporaryFile) {
  // The target is a non-empty folder: the rename fails (as root too, unlike permissions).
  fs::create_directories(dir_ / "busy" / "inside");
  try {
    WriteFileAtomically((dir_ / "busy").string(), "text\n");
    FAIL() << "expected a write error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir_ / "busy").string() + ": write error"),
              std::string::npos)
        << e.what();
  }
  ExpectOnly("busy");
  EXPECT_TRUE(fs::is_directory(dir_ / "busy" / "inside"));
}

TEST_F(OutputFileTest, AMissingFolderIsAnOpenErrorNamingThePath) {
  const std::string path = (dir_ / "missing" / "a.txt").string();
  try {
    WriteFileAtomically(path, "text\n");
    FAIL() << "expected an open error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot open for writing"), std::string::npos)
        << e.what();
  }
}

TEST_F(OutputFileTest, AFullDeviceIsAWriteError) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "/dev/full is not available on this system";
  // A device is written directly (never replaced by a rename); the error surfaces at the flush.
  EXPECT_THROW(WriteFileAtomically("/dev/full", std::string(1 << 16, 'x')), std::runtime_error);
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
}

TEST_F(OutputFileTest, TrajectoryWritersAreAtomicToo) {
  Trajectory trajectory = {{1.0, factors::SE3d()}, {2.0, factors::SE3d()}};
  WriteTumTrajectory((dir_ / "t.txt").string(), trajectory);
  EXPECT_EQ(ReadTumTrajectory((dir_ / "t.txt").string()).size(), 2u);
  EXPECT_THROW(WriteTumTrajectory("/dev/full", trajectory), std::runtime_error);
  ExpectOnly("t.txt");
}

}  // namespace
}  // namespace cairn::io
