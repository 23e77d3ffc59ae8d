// Helpers for the io tests: temporary folders and small copies of the real datasets.
#pragma once

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/io/trajectory_io.h"

namespace cairn::io::test {

namespace fs = std::filesystem;

// Runs f() and expects an io::ParseError whose message is exactly `message`.
template <typename F>
void ExpectError(F&& f, const std::string& message) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected: " << message;
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

// A fresh folder under the system temp directory, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("cairn_io_" + std::string(info != nullptr ? info->name() : "test") + "_" +
             std::to_string(std::random_device{}()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& relative) const { return (path_ / relative).string(); }

 private:
  fs::path path_;
};

inline void WriteText(const std::string& path, const std::string& content) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out << content;
  if (!out) throw std::runtime_error("cannot write " + path);
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

inline std::string JoinLines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

// The 1-based number of the first line of `path` containing `needle` (0 when none).
inline std::size_t LineOf(const std::string& path, const std::string& needle) {
  const std::vector<std::string> lines = ReadLines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find(needle) != std::string::npos) return i + 1;
  }
  return 0;
}

// A EuRoC copy of `source` (a mav0 sequence folder) in `destination`: the sensor.yaml files, the
// header and first `frames` rows of cam0/cam1 data.csv with their images, and the header and
// first `imu_rows` rows of imu0/data.csv.
inline void MakeEurocCopy(const std::string& source, const fs::path& destination, int frames,
                          int imu_rows) {
  const fs::path src = fs::path(source) / "mav0";
  const fs::path dst = destination / "mav0";
  for (const std::string cam : {"cam0", "cam1"}) {
    fs::create_directories(dst / cam / "data");
    fs::copy_file(src / cam / "sensor.yaml", dst / cam / "sensor.yaml");
    const std::vector<std::string> lines = ReadLines((src / cam / "data.csv").string());
    std::vector<std::string> kept(lines.begin(), lines.begin() + 1 + frames);
    WriteText((dst / cam / "data.csv").string(), JoinLines(kept));
    for (int i = 1; i <= frames; ++i) {
      const std::string file = kept[i].substr(kept[i].find(',') + 1);
      fs::copy_file(src / cam / "data" / file, dst / cam / "data" / file);
    }
  }
  fs::create_directories(dst / "imu0");
  fs::copy_file(src / "imu0" / "sensor.yaml", dst / "imu0" / "sensor.yaml");
  const std::vector<std::string> imu = ReadLines((src / "imu0" / "data.csv").string());
  WriteText((dst / "imu0" / "data.csv").string(),
            JoinLines(std::vector<std::string>(imu.begin(), imu.begin() + 1 + imu_rows)));
}

}  // namespace cairn::io::test
