#include "cairn/backend/g2o_io.h"

#include <filesystem>
#include <fstream>
#include <random>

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
