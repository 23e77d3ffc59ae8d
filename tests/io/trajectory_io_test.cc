#include "cairn/io/trajectory_io.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/jacobian_check.h"
#include "common/test_data.h"

namespace cairn::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A fresh temporary folder per test, removed afterwards.
class TrajectoryIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("cairn_trajectory_io_" + std::string(info->name()) + "_" +
                                        std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Write(const std::string& name, const std::string& content) const {
    std::string path = Path(name);
    std::ofstream(path) << content;
    return path;
  }

  fs::path dir_;
};

Trajectory RandomTrajectory(std::mt19937& rng, int n, double t0) {
  Trajectory trajectory;
  std::uniform_real_distribution<double> dt(0.01, 0.2);
  double t = t0;
  for (int i = 0; i < n; ++i) {
    t += dt(rng);
    trajectory.push_back({t, test::RandomPose(rng, 5.0)});
  }
  return trajectory;
}

void ExpectTrajectoriesEqual(const Trajectory& a, const Trajectory& b, double time_tol,
                             double pose_tol) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("pose " + std::to_string(i));
    EXPECT_NEAR(a[i].timestamp, b[i].timestamp, time_tol);
    EXPECT_TRUE(a[i].world_from_body.Matrix().isApprox(b[i].world_from_body.Matrix(), pose_tol))
        << a[i].world_from_body.Matrix() << "\nvs\n"
        << b[i].world_from_body.Matrix();
  }
}

// Expects ParseError for `path` at `line` whose message contains `what`.
template <typename Read>
void ExpectParseError(Read read, const std::string& path, std::size_t line,
                      const std::string& what) {
  try {
    read();
    ADD_FAILURE() << "no ParseError for " << path;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), line);
    const std::string expected_prefix =
        line == 0 ? path + ": " : path + ":" + std::to_string(line) + ": ";
    EXPECT_THAT(e.what(), ::testing::StartsWith(expected_prefix));
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

TEST_F(TrajectoryIoTest, TumRoundTripIsExact) {
  std::mt19937 rng(11);
  SCOPED_TRACE("seed 11");
  const Trajectory trajectory = RandomTrajectory(rng, 50, 1305031102.0);
  WriteTumTrajectory(Path("a.txt"), trajectory);
  const Trajectory read = ReadTumTrajectory(Path("a.txt"));
  // %.9f: 1 ns resolution on the time; 17 digits: the pose is exact up to normalisation.
  ExpectTrajectoriesEqual(trajectory, read, 1e-9, 1e-15);
  // Writing again gives the same file (the writer overwrites the path given).
  WriteTumTrajectory(Path("a.txt"), read);
  ExpectTrajectoriesEqual(read, ReadTumTrajectory(Path("a.txt")), 0.0, 1e-15);
}

TEST_F(TrajectoryIoTest, KittiRoundTripWithAndWithoutTimes) {
  std::mt19937 rng(12);
  SCOPED_TRACE("seed 12");
  const Trajectory trajectory = RandomTrajectory(rng, 40, 0.0);
  WriteKittiTrajectory(Path("poses.txt"), trajectory);
  WriteKittiTimes(Path("times.txt"), trajectory);
  ExpectTrajectoriesEqual(trajectory, ReadKittiTrajectory(Path("poses.txt"), Path("times.txt")),
                          1e-9, 1e-14);
  const Trajectory by_index = ReadKittiTrajectory(Path("poses.txt"));
  ASSERT_EQ(by_index.size(), trajectory.size());
  for (std::size_t i = 0; i < by_index.size(); ++i) {
    EXPECT_EQ(by_index[i].timestamp, static_cast<double>(i));
  }
}

TEST_F(TrajectoryIoTest, EurocRoundTrip) {
  std::mt19937 rng(13);
  SCOPED_TRACE("seed 13");
  Trajectory trajectory = RandomTrajectory(rng, 30, 1403715524.0);
  WriteEurocTrajectory(Path("data.csv"), trajectory);
  // Nanosecond integers of epoch-sized times: double keeps ~0.24 us.
  ExpectTrajectoriesEqual(trajectory, ReadEurocTrajectory(Path("data.csv")), 1e-6, 1e-15);
}

TEST_F(TrajectoryIoTest, ReadsTheHandWrittenFormats) {
  const std::string tum = Write("t.txt",
                                "# ground truth\n"
                                "\n"
                                "1.5 1 2 3 0 0 0 1\r\n"
                                "  2.5\t4 5 6 0 0 1 0\n");
  const Trajectory t = ReadTumTrajectory(tum);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].timestamp, 1.5);
  EXPECT_EQ(t[1].world_from_body.translation(), Eigen::Vector3d(4, 5, 6));
  // qz = 1: 180 degrees about z.
  EXPECT_TRUE(t[1].world_from_body.rotation().Matrix().isApprox(
      Eigen::Vector3d(-1, -1, 1).asDiagonal().toDenseMatrix(), 1e-15));

  // EuRoC 17 columns, quaternion w first, ns times.
  const std::string euroc = Write(
      "e.csv",
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
      "q_RS_z [], v_x, v_y, v_z, bw_x, bw_y, bw_z, ba_x, ba_y, ba_z\n"
      "1403715524907143168,0.5,2.0,0.9,0,0,0,1,0,0,0,0,0,0,0,0,0\n"
      "1403715524912143104, 0.6, 2.1, 1.0, 1, 0, 0, 0, 0,0,0,0,0,0,0,0,0\n");
  const Trajectory e = ReadEurocTrajectory(euroc);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].timestamp, 1403715524907143168.0 / 1e9);
  EXPECT_TRUE(e[0].world_from_body.rotation().Matrix().isApprox(
      Eigen::Vector3d(-1, -1, 1).asDiagonal().toDenseMatrix(), 1e-15));  // qz = 1.
  EXPECT_TRUE(e[1].world_from_body.rotation().Matrix().isIdentity(1e-15));

  const std::string kitti = Write("k.txt", "1 0 0 10 0 1 0 20 0 0 1 30\n");
  const Trajectory k = ReadKittiTrajectory(kitti);
  ASSERT_EQ(k.size(), 1u);
  EXPECT_EQ(k[0].world_from_body.translation(), Eigen::Vector3d(10, 20, 30));
}

TEST_F(TrajectoryIoTest, RealFilesHaveTheDocumentedSizes) {
  CAIRN_REQUIRE_DATA(tum, "evo_test_trajectories/fr2_desk_groundtruth.txt");
  CAIRN_REQUIRE_DATA(euroc, "evo_test_trajectories/V102_groundtruth.csv");
  CAIRN_REQUIRE_DATA(kitti, "evo_test_trajectories/KITTI_00_gt.txt");
  CAIRN_REQUIRE_DATA(times, "evo_test_trajectories/KITTI_00_gt_times.txt");
  // fr2/desk has a duplicated time at line 10863: rejected by default, kept on request.
  ExpectParseError([&] { ReadTumTrajectory(tum); }, tum, 10863, "duplicate timestamp");
  ReadOptions options;
  options.allow_duplicate_timestamps = true;
  EXPECT_EQ(ReadTumTrajectory(tum, options).size(), 20957u);
  EXPECT_EQ(ReadEurocTrajectory(euroc).size(), 16702u);
  const Trajectory k = ReadKittiTrajectory(kitti, times);
  ASSERT_EQ(k.size(), 4541u);
  EXPECT_NEAR(k[1].timestamp, 1.037359e-01, 1e-12);
}

TEST_F(TrajectoryIoTest, MissingFileNamesTheFile) {
  const std::string missing = Path("does_not_exist.txt");
  ExpectParseError([&] { ReadTumTrajectory(missing); }, missing, 0, "cannot open");
  ExpectParseError([&] { ReadKittiTrajectory(missing); }, missing, 0, "cannot open");
  ExpectParseError([&] { ReadEurocTrajectory(missing); }, missing, 0, "cannot open");
  const std::string poses = Write("k.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  ExpectParseError([&] { ReadKittiTrajectory(poses, missing); }, missing, 0, "cannot open");
}

TEST_F(TrajectoryIoTest, TumErrorsNameFileAndLine) {
  const std::string header = "# comment\n1.0 0 0 0 0 0 0 1\n";  // Line 3 is the bad one.
  struct Case {
    std::string line;
    std::string what;
  };
  const Case cases[] = {
      {"2.0 0 0 0 0 0 1\n", "expected 8 columns, found 7"},
      {"2.0 0 0 0 0 0 0 1 5\n", "expected 8 columns, found 9"},
      {"2.0 0 0 abc 0 0 0 1\n", "column 4: 'abc' is not a number"},
      {"2.0 0 0 1.5x 0 0 0 1\n", "is not a number"},
      {"2.0 0 0 nan 0 0 0 1\n", "non-finite"},
      {"2.0 0 0 0 0 0 0 inf\n", "non-finite"},
      {"2.0 0 0 0 0 0 0 0\n", "quaternion is not unit"},
      {"2.0 0 0 0 0 0 0 2\n", "quaternion is not unit"},
      {"1.0 0 0 0 0 0 0 1\n", "duplicate timestamp"},
      {"0.5 0 0 0 0 0 0 1\n", "non-monotonic timestamp"},
  };
  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    const std::string path = Write("bad" + std::to_string(k++) + ".txt", header + c.line);
    ExpectParseError([&] { ReadTumTrajectory(path); }, path, 3, c.what);
  }
}

TEST_F(TrajectoryIoTest, KittiErrorsNameFileAndLine) {
  const std::string good = "1 0 0 0 0 1 0 0 0 0 1 0\n";
  struct Case {
    std::string line;
    std::string what;
  };
  const Case cases[] = {
      {"1 0 0 0 0 1 0 0 0 0 1\n", "expected 12 columns, found 11"},
      {"1 0 0 0 0 1 0 0 0 0 1 x\n", "column 12: 'x' is not a number"},
      {"1 0 0 nan 0 1 0 0 0 0 1 0\n", "non-finite"},
      {"2 0 0 0 0 1 0 0 0 0 1 0\n", "not a rotation"},
      {"-1 0 0 0 0 1 0 0 0 0 1 0\n", "not a rotation"},  // det = -1.
  };
  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    const std::string path = Write("bad" + std::to_string(k++) + ".txt", good + c.line);
    ExpectParseError([&] { ReadKittiTrajectory(path); }, path, 2, c.what);
  }
  // Times file errors.
  const std::string poses = Write("poses.txt", good + good);
  const std::string dup = Write("dup.txt", "0.0\n0.0\n");
  ExpectParseError([&] { ReadKittiTrajectory(poses, dup); }, dup, 2, "duplicate timestamp");
  const std::string back = Write("back.txt", "1.0\n0.5\n");
  ExpectParseError([&] { ReadKittiTrajectory(poses, back); }, back, 2, "non-monotonic");
  const std::string few = Write("few.txt", "0.0\n");
  ExpectParseError([&] { ReadKittiTrajectory(poses, few); }, few, 1, "only 1 times for the 2");
  const std::string many = Write("many.txt", "0.0\n1.0\n2.0\n");
  ExpectParseError([&] { ReadKittiTrajectory(poses, many); }, many, 3, "more times than");
  const std::string nan = Write("nan.txt", "0.0\nnan\n");
  ExpectParseError([&] { ReadKittiTrajectory(poses, nan); }, nan, 2, "non-finite");
}

TEST_F(TrajectoryIoTest, EurocErrorsNameFileAndLine) {
  const std::string header = "#timestamp [ns],x,y,z,qw,qx,qy,qz\n100,0,0,0,1,0,0,0\n";
  struct Case {
    std::string line;
    std::string what;
  };
  const Case cases[] = {
      {"200,0,0,0,1,0,0\n", "expected 8 or 17 columns, found 7"},
      {"200,0,0,0,1,0,0,0,0\n", "expected 8 or 17 columns, found 9"},
      {"200,0,,0,1,0,0,0\n", "column 3: '' is not a number"},
      {"200,0,y,0,1,0,0,0\n", "column 3: 'y' is not a number"},
      {"200,0,0,NaN,1,0,0,0\n", "non-finite"},
      {"200,0,0,0,0,0,0,0\n", "quaternion is not unit"},
      {"100,0,0,0,1,0,0,0\n", "duplicate timestamp"},
      {"50,0,0,0,1,0,0,0\n", "non-monotonic timestamp"},
  };
  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    const std::string path = Write("bad" + std::to_string(k++) + ".csv", header + c.line);
    ExpectParseError([&] { ReadEurocTrajectory(path); }, path, 3, c.what);
  }
}

TEST_F(TrajectoryIoTest, DuplicatesAcceptedOnRequestButNeverDecreasingTimes) {
  ReadOptions options;
  options.allow_duplicate_timestamps = true;
  const std::string dup = Write("dup.txt", "1 0 0 0 0 0 0 1\n1 5 0 0 0 0 0 1\n");
  const Trajectory t = ReadTumTrajectory(dup, options);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].world_from_body.translation().x(), 5.0);
  const std::string back = Write("back.txt", "1 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n");
  ExpectParseError([&] { ReadTumTrajectory(back, options); }, back, 2, "non-monotonic");
  const std::string csv = Write("dup.csv", "5,0,0,0,1,0,0,0\n5,0,0,0,1,0,0,0\n");
  EXPECT_EQ(ReadEurocTrajectory(csv, options).size(), 2u);
}

TEST_F(TrajectoryIoTest, CorruptedCopiesOfRealFiles) {
  CAIRN_REQUIRE_DATA(tum, "evo_test_trajectories/freiburg1_xyz-groundtruth.txt");
  // Swap lines 10 and 11 of a real file (non-monotonic at line 11).
  std::ifstream in(tum);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 20u);
  std::swap(lines[9], lines[10]);
  std::string content;
  for (const std::string& l : lines) content += l + "\n";
  const std::string path = Write("swapped.txt", content);
  ExpectParseError([&] { ReadTumTrajectory(path); }, path, 11, "non-monotonic timestamp");
}

TEST_F(TrajectoryIoTest, WriterErrorNamesTheFile) {
  const std::string path = Path("no_such_dir/out.txt");
  try {
    WriteTumTrajectory(path, {});
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST(TrajectoryFormat, NamesRoundTrip) {
  for (const TrajectoryFormat f :
       {TrajectoryFormat::kTum, TrajectoryFormat::kKitti, TrajectoryFormat::kEuroc}) {
    EXPECT_EQ(TrajectoryFormatFromString(ToString(f)), f);
  }
  try {
    TrajectoryFormatFromString("bag");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("tum, kitti, euroc"));
  }
}

TEST(ReadOptions, CheckNamesTheField) {
  ReadOptions options;
  options.quaternion_norm_tolerance = -1.0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  EXPECT_THROW(ReadTumTrajectory("x", options), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::io
