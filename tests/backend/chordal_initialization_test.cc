#include "cairn/backend/chordal_initialization.h"

#include <random>

#include <gtest/gtest.h>

#include "cairn/backend/g2o_io.h"
#include "common/jacobian_check.h"
#include "common/test_data.h"

namespace cairn::backend {
namespace {

// A loop of n random poses with odometry and a few random chords, measured exactly.
PoseGraph NoiseFreeGraph(std::mt19937& rng, int n, std::map<int, factors::SE3d>* truth) {
  PoseGraph g;
  (*truth)[0] = factors::SE3d();
  for (int i = 1; i < n; ++i) {
    (*truth)[i] = (*truth)[i - 1] * test::RandomPose(rng, 1.0);
  }
  auto add = [&](int i, int j) {
    PoseGraphEdge e;
    e.from = i;
    e.to = j;
    e.from_T_to = truth->at(i).Inverse() * truth->at(j);
    g.edges.push_back(e);
  };
  for (int i = 0; i + 1 < n; ++i) add(i, i + 1);
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int k = 0; k < n / 2; ++k) {
    const int i = pick(rng), j = pick(rng);
    if (i != j) add(i, j);
  }
  return g;
}

TEST(ChordalInitialization, RecoversNoiseFreeGraphExactly) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    std::mt19937 rng(seed);
    std::map<int, factors::SE3d> truth;
    const PoseGraph g = NoiseFreeGraph(rng, 30, &truth);
    const auto poses = ChordalInitialization(g);
    ASSERT_EQ(poses.size(), truth.size());
    for (const auto& [id, T] : truth) {
      EXPECT_TRUE(poses.at(id).Matrix().isApprox(T.Matrix(), 1e-9)) << "vertex " << id;
    }
    EXPECT_NEAR(SeSyncObjective(g, poses), 0.0, 1e-16 * g.edges.size() + 1e-14);
  }
}

TEST(ChordalInitialization, AnchorsTheChosenVertex) {
  std::mt19937 rng(9);
  std::map<int, factors::SE3d> truth;
  const PoseGraph g = NoiseFreeGraph(rng, 10, &truth);
  ChordalInitializationOptions options;
  options.anchor_id = 4;
  const auto poses = ChordalInitialization(g, options);
  EXPECT_TRUE(poses.at(4).Matrix().isIdentity(1e-12));
  // Relative poses are those of the truth.
  const factors::SE3d expected = truth.at(4).Inverse() * truth.at(7);
  EXPECT_TRUE(poses.at(7).Matrix().isApprox(expected.Matrix(), 1e-9));
}

TEST(ChordalInitialization, RejectsDisconnectedAndEmptyGraphs) {
  PoseGraph g;
  EXPECT_THROW(ChordalInitialization(g), std::invalid_argument);
  PoseGraphEdge e;
  e.from = 0;
  e.to = 1;
  g.edges.push_back(e);
  e.from = 2;
  e.to = 3;
  g.edges.push_back(e);
  EXPECT_THROW(ChordalInitialization(g), std::invalid_argument);
  ChordalInitializationOptions options;
  options.anchor_id = 42;
  g.edges.pop_back();
  EXPECT_THROW(ChordalInitialization(g, options), std::invalid_argument);
}

TEST(SeSyncObjective, MatchesHandComputedValue) {
  // One edge, identity measurement, information diag(2, 2, 2, 1, 1, 1) on [t; phi]:
  // tau = 3 / tr(I/2) = 2; kappa = 3 / (2 tr((4 I)^-1)) = 2.
  PoseGraph g;
  PoseGraphEdge e;
  e.from = 0;
  e.to = 1;
  e.information.diagonal() << 2, 2, 2, 1, 1, 1;
  g.edges.push_back(e);
  const IsotropicWeights w = SeSyncWeights(e);
  EXPECT_NEAR(w.tau, 2.0, 1e-15);
  EXPECT_NEAR(w.kappa, 2.0, 1e-15);
  std::map<int, factors::SE3d> poses;
  poses[0] = factors::SE3d();
  // Translation error (1, 0, 0); rotation by angle a about z: |I - Rz(a)|_F^2 = 4 (1 - cos a).
  const double a = 0.3;
  poses[1] = factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0, 0, a)), Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(SeSyncObjective(g, poses), 2.0 * 1.0 + 2.0 * 4.0 * (1.0 - std::cos(a)), 1e-12);
  poses.erase(1);
  EXPECT_THROW(SeSyncObjective(g, poses), std::invalid_argument);
}

TEST(ChordalInitializationRealData, SphereIsCloseToThePublishedOptimum) {
  CAIRN_REQUIRE_DATA(path, "pose_graph_benchmarks_sesync/sphere2500.g2o");
  const PoseGraph g = ReadG2o(path);
  const auto poses = ChordalInitialization(g);
  const double f = SeSyncObjective(g, poses);
  std::printf("sphere2500: SE-Sync objective after chordal initialisation %.6g (optimum 1.687e3)\n",
              f);
  // Chordal initialisation lands near, not at, the optimum: above it, and within a factor 2 on
  // this low-noise synthetic graph (a wrong weighting or solve gives orders of magnitude more).
  EXPECT_GT(f, 1.687e3 * 0.999);
  EXPECT_LT(f, 2.0 * 1.687e3);
}

}  // namespace
}  // namespace cairn::backend
