#include "cairn/backend/g2o_io.h"

#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <utility>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/jacobian_check.h"
#include "common/test_data.h"

namespace cairn::backend {
namespace {

namespace fs = std::filesystem;

class G2oIoTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("cairn_g2o_" + std::to_string(::getpid()) + "_" +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Expects ReadG2o to throw a message that names `path:line` and contains `what`.
  void ExpectError(const std::string& text, int line, const std::string& what) {
    const std::string path = Write("bad.g2o", text);
    try {
      ReadG2o(path);
      FAIL() << "no error for:\n" << text;
    } catch (const G2oError& e) {
      EXPECT_THAT(e.what(), testing::HasSubstr(path + ":" + std::to_string(line) + ":"));
      EXPECT_THAT(e.what(), testing::HasSubstr(what));
    }
  }
  fs::path dir_;
};

constexpr char kVertex0[] = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
constexpr char kVertex1[] = "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
constexpr char kEdgeInfo[] = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 4 0 0 4 0 4\n";

TEST_F(G2oIoTest, ReadsVerticesEdgesAndConvertsInformation) {
  const std::string path =
      Write("ok.g2o", std::string("# comment\n") + kVertex0 + kVertex1 +
                          "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476" +
                          kEdgeInfo);
  const PoseGraph g = ReadG2o(path);
  ASSERT_EQ(g.poses.size(), 2u);
  ASSERT_EQ(g.edges.size(), 1u);
  EXPECT_NEAR(g.poses.at(1).translation().x(), 1.0, 1e-15);
  EXPECT_NEAR(g.edges[0].from_T_to.rotation().Log().z(), M_PI / 2, 1e-12);
  // Rotation information 4 on qvec is 1 on phi = 2 qvec.
  EXPECT_NEAR(g.edges[0].information(3, 3), 1.0, 1e-15);
  EXPECT_NEAR(g.edges[0].information(0, 0), 1.0, 1e-15);
}

TEST_F(G2oIoTest, RoundTripIsExact) {
  std::mt19937 rng(5);
  PoseGraph g;
  for (int i = 0; i < 20; ++i) g.poses[i] = test::RandomPose(rng);
  for (int i = 0; i + 1 < 20; ++i) {
    PoseGraphEdge e;
    e.from = i;
    e.to = i + 1;
    e.from_T_to = test::RandomPose(rng);
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Random();
    e.information = A * A.transpose() + Matrix6d::Identity();
    g.edges.push_back(e);
  }
  const std::string path = (dir_ / "rt.g2o").string();
  WriteG2o(path, g);
  const PoseGraph r = ReadG2o(path);
  ASSERT_EQ(r.poses.size(), g.poses.size());
  ASSERT_EQ(r.edges.size(), g.edges.size());
  for (const auto& [id, T] : g.poses) {
    EXPECT_TRUE(r.poses.at(id).Matrix().isApprox(T.Matrix(), 1e-15)) << "vertex " << id;
  }
  for (size_t k = 0; k < g.edges.size(); ++k) {
    EXPECT_EQ(r.edges[k].from, g.edges[k].from);
    EXPECT_EQ(r.edges[k].to, g.edges[k].to);
    EXPECT_TRUE(r.edges[k].from_T_to.Matrix().isApprox(g.edges[k].from_T_to.Matrix(), 1e-15));
    EXPECT_TRUE(r.edges[k].information.isApprox(g.edges[k].information, 1e-14));
  }
}

TEST_F(G2oIoTest, MalformedLinesNameFileAndLine) {
  const std::string edge01 = "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1";
  ExpectError(std::string(kVertex0) + "VERTEX_SE3:QUAT 1 1 0 0 0 0 1\n", 2, "missing value");
  ExpectError(std::string(kVertex0) + "VERTEX_SE3:QUAT 1 1 0 abc 0 0 0 1\n", 2, "not a number");
  ExpectError(std::string(kVertex0) + "VERTEX_SE3:QUAT 1 1 0 nan 0 0 0 1\n", 2, "non-finite");
  ExpectError(std::string(kVertex0) + "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 2\n", 2, "quaternion norm");
  ExpectError(std::string(kVertex0) + kVertex0, 2, "duplicate vertex id 0");
  ExpectError(std::string(kVertex0) + kVertex1 + edge01 + " 1 2 3\n", 3, "missing value");
  ExpectError(
      std::string(kVertex0) + kVertex1 + edge01 + " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 4 0 0 4 0 4 7\n",
      3, "unexpected extra value '7'");
  ExpectError(std::string(kVertex0) + "EDGE_SE3:QUAT 0 0 1 0 0 0 0 0 1" + kEdgeInfo, 2,
              "to itself");
  // Values that overflow a double, or make the weighted squared residual overflow (issue 14
  // item 7: a 1e308 measurement gave cost -1 and exit 0).
  ExpectError(std::string(kVertex0) + "VERTEX_SE3:QUAT 1 1e400 0 0 0 0 0 1\n", 2,
              "'1e400' is out of the range of a double (x)");
  ExpectError(std::string(kVertex0) + kVertex1 + "EDGE_SE3:QUAT 0 1 1e308 0 0 0 0 0 1" + kEdgeInfo,
              3, "'1e308' is too large for x");
  ExpectError(
      std::string(kVertex0) + kVertex1 + edge01 + " 1e60 0 0 0 0 0 1 0 0 0 0 1 0 0 0 4 0 0 4 0 4\n",
      3, "'1e60' is too large for information entry");
  ExpectError(std::string(kVertex0) + "VERTEX_SE3:QUAT 1 1 -inf 0 0 0 0 1\n", 2, "non-finite");
  ExpectError(std::string(kVertex0) + "VERTEX_SE3:QUAT -1 0 0 0 0 0 0 1\n", 2, "non-negative");
  ExpectError("EDGE_SE2 0 1 0 0 0 1 0 0 1 0 1\n", 1, "2D tag");
  ExpectError("VERTEX_XYZ 0 1 2 3\n", 1, "unknown tag");
}

TEST_F(G2oIoTest, EdgeToMissingVertexAndMissingFile) {
  const std::string path =
      Write("missing.g2o", std::string(kVertex0) + "EDGE_SE3:QUAT 0 5 1 0 0 0 0 0 1" + kEdgeInfo);
  EXPECT_THROW(ReadG2o(path), G2oError);
  try {
    ReadG2o((dir_ / "nope.g2o").string());
    FAIL();
  } catch (const G2oError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("nope.g2o: cannot open"));
  }
}

// ---- 2D graphs

constexpr char kVertex2d0[] = "VERTEX_SE2 0 0 0 0\n";
constexpr char kVertex2d1[] = "VERTEX_SE2 1 1 0 0.5\n";
constexpr char kEdge2dInfo[] = " 10 0 0 10 0 40\n";

TEST_F(G2oIoTest, Reads2dGraphsWithFixLines) {
  const std::string path = Write("ok2d.g2o", std::string("# planar\n") + kVertex2d0 + kVertex2d1 +
                                                 "FIX 0\n" + "EDGE_SE2 0 1 1 0 7 10 1 2 20 3 40\n");
  const G2oGraph read = ReadG2oGraph(path);
  EXPECT_EQ(read.dimension, 2);
  EXPECT_EQ(read.num_edges(), 1);
  EXPECT_EQ(read.not_positive_definite, 0);
  const PoseGraph2d& g = read.graph_2d;
  ASSERT_EQ(g.poses.size(), 2u);
  EXPECT_EQ(g.poses.at(1).angle, 0.5);
  EXPECT_EQ(g.fixed, std::set<int>({0}));
  // An angle outside [-pi, pi) is wrapped; the matrix is stored as read (upper triangle).
  EXPECT_NEAR(g.edges[0].from_T_to.angle, 7.0 - 2 * M_PI, 1e-15);
  Eigen::Matrix3d expected;
  expected << 10, 1, 2, 1, 20, 3, 2, 3, 40;
  EXPECT_EQ(g.edges[0].information, expected);
  EXPECT_NO_THROW(g.Check());
  // The 3D reader refuses 2D files; ReadG2oGraph reads 3D ones.
  EXPECT_THROW(ReadG2o(path), G2oError);
  const std::string path3 = Write(
      "ok3d.g2o", std::string(kVertex0) + kVertex1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1" + kEdgeInfo);
  const G2oGraph read3 = ReadG2oGraph(path3);
  EXPECT_EQ(read3.dimension, 3);
  EXPECT_EQ(read3.graph_3d.edges.size(), 1u);
}

TEST_F(G2oIoTest, RoundTrip2dIsExact) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  PoseGraph2d g;
  for (int i = 0; i < 30; ++i) g.poses[i] = factors::SE2d(u(rng), u(rng), u(rng));
  for (int i = 0; i + 1 < 30; ++i) {
    const Eigen::Matrix3d A = Eigen::Matrix3d::Random();
    const Eigen::Matrix3d info = A * A.transpose() + Eigen::Matrix3d::Identity();
    // Exactly symmetric (the file holds the upper triangle).
    g.edges.push_back({i, (i * 7 + 1) % 30, factors::SE2d(u(rng), u(rng), u(rng)),
                       0.5 * (info + info.transpose())});
  }
  g.fixed = {0, 4};
  const std::string path = (dir_ / "rt2d.g2o").string();
  WriteG2o(path, g);
  const G2oGraph r = ReadG2oGraph(path);
  ASSERT_EQ(r.dimension, 2);
  const PoseGraph2d& h = r.graph_2d;
  EXPECT_EQ(h.fixed, g.fixed);
  ASSERT_EQ(h.poses.size(), g.poses.size());
  ASSERT_EQ(h.edges.size(), g.edges.size());
  for (const auto& [id, T] : g.poses) {
    EXPECT_EQ(h.poses.at(id).translation, T.translation) << "vertex " << id;
    EXPECT_EQ(h.poses.at(id).angle, T.angle) << "vertex " << id;
  }
  for (size_t k = 0; k < g.edges.size(); ++k) {
    EXPECT_EQ(h.edges[k].from, g.edges[k].from);
    EXPECT_EQ(h.edges[k].to, g.edges[k].to);
    EXPECT_EQ(h.edges[k].from_T_to.translation, g.edges[k].from_T_to.translation);
    EXPECT_EQ(h.edges[k].from_T_to.angle, g.edges[k].from_T_to.angle);
    EXPECT_EQ(h.edges[k].information, g.edges[k].information);
  }
}

// Expects ReadG2oGraph to throw a message that names `path:line` and contains `what`.
void ExpectGraphError(const std::string& path, int line, const std::string& what) {
  try {
    ReadG2oGraph(path);
    FAIL() << "no error for " << path;
  } catch (const G2oError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr(path + ":" + std::to_string(line) + ":"));
    EXPECT_THAT(e.what(), testing::HasSubstr(what));
  }
}

TEST_F(G2oIoTest, Malformed2dLinesNameFileAndLine) {
  const std::string v = std::string(kVertex2d0) + kVertex2d1;
  const std::pair<std::string, std::pair<int, std::string>> cases[] = {
      {v + "VERTEX_SE2 2 1 0\n", {3, "missing value for theta"}},
      {v + "VERTEX_SE2 2 1 x 0\n", {3, "'x' is not a number (y)"}},
      {v + "VERTEX_SE2 2 1 0 inf\n", {3, "non-finite value for theta"}},
      {v + "VERTEX_SE2 1 1 0 0\n", {3, "duplicate vertex id 1"}},
      {v + "EDGE_SE2 0 1 1 0 0 10 0 0 10 0\n", {3, "missing value for information entry"}},
      {v + "EDGE_SE2 0 1 1 0 0 10 0 0 10 0 40 5\n", {3, "unexpected extra value '5'"}},
      {v + "EDGE_SE2 1 1 1 0 0" + kEdge2dInfo, {3, "to itself"}},
      {v + "EDGE_SE2 0 -1 1 0 0" + kEdge2dInfo, {3, "non-negative"}},
      {v + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1" + kEdgeInfo, {3, "in a 2D graph (line 1)"}},
      {std::string(kVertex0) + kVertex2d1, {2, "VERTEX_SE2 in a 3D graph (line 1)"}},
      {v + "FIX\n", {3, "missing value for fixed vertex id"}},
      {v + "FIX 0 9\n", {3, "FIX names vertex 9"}},
      {v + "EDGE_SE2 0 1 1 0 0 10 0 0 10 0 -40\n",
       {3, "edge 0 -> 1 is not positive definite (1 of 1 edges); choose a repair"}},
  };
  int k = 0;
  for (const auto& [text, expected] : cases) {
    SCOPED_TRACE(text);
    ExpectGraphError(Write("bad" + std::to_string(k++) + ".g2o", text), expected.first,
                     expected.second);
  }
  const std::string missing = Write("missing2d.g2o", v + "EDGE_SE2 0 5 1 0 0" + kEdge2dInfo);
  EXPECT_THROW(ReadG2oGraph(missing), G2oError);
  // Issue 14 item 9: a directory said "pose graph is empty".
  try {
    ReadG2oGraph(dir_.string());
    ADD_FAILURE() << "no exception";
  } catch (const G2oError& e) {
    EXPECT_EQ(std::string(e.what()), dir_.string() + ": is a directory, not a g2o file");
  }
}

TEST(G2oIoRealData, ReadsSeSyncBenchmarks) {
  CAIRN_REQUIRE_DATA(dir, "pose_graph_benchmarks_sesync");
  const PoseGraph tiny = ReadG2o(dir + "/tinyGrid3D.g2o");
  EXPECT_EQ(tiny.poses.size(), 9u);
  EXPECT_EQ(tiny.edges.size(), 11u);
  EXPECT_NO_THROW(tiny.Check());
  const PoseGraph garage = ReadG2o(dir + "/parking-garage.g2o");
  EXPECT_EQ(garage.poses.size(), 1661u);
  EXPECT_EQ(garage.edges.size(), 6275u);
}

}  // namespace
}  // namespace cairn::backend
