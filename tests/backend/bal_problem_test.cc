#include "cairn/backend/bal_problem.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_data.h"

namespace cairn::backend {
namespace {

using ::testing::HasSubstr;

constexpr char kLadybugShrink[] = "bal_ladybug_rootba/problem-49-7776-pre-shrink-1800.txt";
constexpr char kLadybug[] = "bal_ladybug_rootba/problem-49-7776-pre.txt";

std::string TempPath(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "cairn_bal_problem_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

std::string WriteText(const std::string& name, const std::string& text) {
  std::string path = TempPath(name);
  std::ofstream(path) << text;
  return path;
}

// Line 1: header; lines 2-4: observations; lines 5-22: the 2 cameras; lines 23-28: the 2 points.
std::string ValidText() {
  std::string text = "2 2 3\n0 0 -1.5 2.5\n1 0 3.25e1 -4\n1 1 0.5 0.25\n";
  for (int i = 0; i < 18; ++i) text += std::to_string(0.01 * (i + 1)) + "\n";
  for (int i = 0; i < 6; ++i) text += std::to_string(-1.0 - i) + "\n";
  return text;
}

// ValidText with line `line` (1-based) replaced by `replacement`.
std::string WithLine(int line, const std::string& replacement) {
  const std::string text = ValidText();
  std::string out;
  size_t begin = 0;
  for (int l = 1; begin < text.size(); ++l) {
    const size_t end = text.find('\n', begin);
    out += (l == line ? replacement : text.substr(begin, end - begin)) + "\n";
    begin = end + 1;
  }
  return out;
}

// Expects ReadBal(text) to throw a BalError "<path>:<line>: ..." containing `what`.
void ExpectError(const std::string& name, const std::string& text, int line,
                 const std::string& what) {
  SCOPED_TRACE(name);
  const std::string path = WriteText(name + ".txt", text);
  try {
    ReadBal(path);
    ADD_FAILURE() << "no error for " << name;
  } catch (const BalError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":" + std::to_string(line) + ": "));
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

BalProblem RandomProblem(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  BalProblem p;
  p.cameras.resize(kBalCameraSize * 4);
  p.points.resize(kBalPointSize * 20);
  for (double& v : p.cameras) v = u(rng) / 3.0;
  for (double& v : p.points) v = u(rng) / 7.0;
  for (int k = 0; k < 50; ++k) {
    const double x = u(rng), y = u(rng);
    p.observations.push_back({k % 4, (k * 7) % 20, Eigen::Vector2d(x, y)});
  }
  return p;
}

TEST(BalProblem, ReadsAValidFile) {
  const BalProblem p = ReadBal(WriteText("valid.txt", ValidText()));
  ASSERT_EQ(p.num_cameras(), 2);
  ASSERT_EQ(p.num_points(), 2);
  ASSERT_EQ(p.num_observations(), 3);
  EXPECT_EQ(p.observations[1].camera, 1);
  EXPECT_EQ(p.observations[1].point, 0);
  EXPECT_EQ(p.observations[1].uv, Eigen::Vector2d(32.5, -4.0));
  EXPECT_DOUBLE_EQ(p.camera(1)[0], 0.10);
  EXPECT_DOUBLE_EQ(p.camera(1)[8], 0.18);
  EXPECT_DOUBLE_EQ(p.point(1)[2], -6.0);
}

TEST(BalProblem, RoundTripIsExact) {
  const BalProblem p = RandomProblem(42);
  const std::string path = TempPath("round_trip.txt");
  WriteBal(path, p);
  const BalProblem q = ReadBal(path);
  EXPECT_EQ(q.cameras, p.cameras);
  EXPECT_EQ(q.points, p.points);
  ASSERT_EQ(q.num_observations(), p.num_observations());
  for (int k = 0; k < p.num_observations(); ++k) {
    EXPECT_EQ(q.observations[k].camera, p.observations[k].camera);
    EXPECT_EQ(q.observations[k].point, p.observations[k].point);
    EXPECT_EQ(q.observations[k].uv, p.observations[k].uv);
  }
}

TEST(BalProblem, MalformedFilesNameFileAndLine) {
  ExpectError("bad_header", WithLine(1, "2 two 3"), 1, "'two' is not an integer");
  ExpectError("negative_count", WithLine(1, "2 -2 3"), 1, "out of range");
  ExpectError("no_cameras", WithLine(1, "0 2 3"), 1, "no cameras");
  ExpectError("bad_number", WithLine(3, "1 0 3.25e1x -4"), 3, "'3.25e1x' is not a number");
  ExpectError("camera_out_of_range", WithLine(2, "2 0 -1.5 2.5"), 2,
              "camera index of observation 0 is 2, out of range [0, 2)");
  ExpectError("point_out_of_range", WithLine(4, "1 5 0.5 0.25"), 4,
              "point index of observation 2 is 5, out of range [0, 2)");
  ExpectError("fractional_index", WithLine(4, "1.5 1 0.5 0.25"), 4, "is not an integer");
  ExpectError("nan_camera", WithLine(6, "nan"), 6, "non-finite value 'nan' for w1 of camera 0");
  ExpectError("inf_point", WithLine(28, "-inf"), 28, "non-finite value '-inf' for z of point 1");
  // Truncated: the last point coordinate is missing; the error points at the end of the file.
  std::string truncated = ValidText();
  truncated = truncated.substr(0, truncated.rfind('\n', truncated.size() - 2) + 1);
  ExpectError("truncated", truncated, 28, "unexpected end of file: missing z of point 1");
  ExpectError("truncated_observations", "2 2 3\n0 0 1 2\n1 0 3", 3, "missing y of observation 1");
  ExpectError("extra_value", ValidText() + "7\n", 29, "unexpected extra value '7'");
  ExpectError("empty", "", 1, "missing header: number of cameras");
  EXPECT_THROW(ReadBal(TempPath("does_not_exist.txt")), BalError);
}

TEST(BalProblem, CheckRejectsInconsistentProblems) {
  BalProblem p = RandomProblem(3);
  EXPECT_NO_THROW(p.Check());
  BalProblem bad = p;
  bad.observations[3].camera = 4;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  bad = p;
  bad.points.push_back(1.0);
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  bad = p;
  bad.cameras[5] = NAN;
  EXPECT_THROW(WriteBal(TempPath("bad.txt"), bad), std::invalid_argument);
}

TEST(BalProblem, LoadsTheLadybugShrinkFileWithTheHeaderCounts) {
  CAIRN_REQUIRE_DATA(path, kLadybugShrink);
  const BalProblem p = ReadBal(path);
  EXPECT_EQ(p.num_cameras(), 49);
  EXPECT_EQ(p.num_points(), 1800);
  EXPECT_EQ(p.num_observations(), 10863);
  EXPECT_NO_THROW(p.Check());
  const double cost = BalCost(p);
  EXPECT_TRUE(std::isfinite(cost));
  EXPECT_GT(cost, 0.0);
}

TEST(BalProblem, LoadsTheFullLadybugFile) {
  CAIRN_REQUIRE_DATA(path, kLadybug);
  const BalProblem p = ReadBal(path);
  EXPECT_EQ(p.num_cameras(), 49);
  EXPECT_EQ(p.num_points(), 7776);
  EXPECT_EQ(p.num_observations(), 31843);
  // The initial cost Ceres reports for this file (both solves of cairn_bench_ba).
  EXPECT_NEAR(BalCost(p), 8.509125e5, 1.0);
}

TEST(BalProblem, NormalizationKeepsTheReprojectionErrors) {
  CAIRN_REQUIRE_DATA(path, kLadybugShrink);
  BalProblem p = ReadBal(path);
  const double before = BalCost(p);
  const double scale = NormalizeBal(&p);
  EXPECT_GT(scale, 0.0);
  EXPECT_NEAR(BalCost(p), before, 1e-9 * before);
  // The point cloud is now centred with median absolute deviation 100.
  std::vector<double> x;
  x.reserve(static_cast<std::size_t>(p.num_points()));
  for (int j = 0; j < p.num_points(); ++j) x.push_back(p.point(j)[0]);
  std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
  EXPECT_NEAR(x[x.size() / 2], 0.0, 1e-9);
}

}  // namespace
}  // namespace cairn::backend
