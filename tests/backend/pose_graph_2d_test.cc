#include "cairn/backend/pose_graph_2d.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/backend/g2o_io.h"
#include "common/test_data.h"

namespace cairn::backend {
namespace {

using factors::SE2d;
constexpr double kPi = 3.14159265358979323846;

// Truth on a circle of radius 5 m, heading along the tangent; a second lap 1 m further out.
std::vector<SE2d> CircleTrajectory(int n) {
  std::vector<SE2d> poses;
  for (int i = 0; i < n; ++i) {
    const double a = 4.0 * kPi * i / n;
    const double r = i < n / 2 ? 5.0 : 6.0;
    poses.emplace_back(r * std::cos(a), r * std::sin(a), a + kPi / 2);
  }
  return poses;
}

// Odometry and loop edges measured with noise of the given sigmas; vertices from chaining
// odometry (the usual drifting start).
PoseGraph2d NoisyGraph(const std::vector<SE2d>& truth, double sigma_t, double sigma_r,
                       std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  auto noisy = [&](const SE2d& Z) {
    const double dx = sigma_t * n(rng), dy = sigma_t * n(rng), da = sigma_r * n(rng);
    return Z * SE2d(dx, dy, da);
  };
  PoseGraph2d g;
  Eigen::Matrix3d info = Eigen::Matrix3d::Identity();
  info.diagonal() << 1.0 / (sigma_t * sigma_t), 1.0 / (sigma_t * sigma_t),
      1.0 / (sigma_r * sigma_r);
  const int N = static_cast<int>(truth.size());
  auto add = [&](int i, int j) {
    g.edges.push_back({i, j, noisy(truth[i].Inverse() * truth[j]), info});
  };
  for (int i = 0; i + 1 < N; ++i) add(i, i + 1);
  for (int i = 0; i + N / 2 < N; i += 5) add(i, i + N / 2);  // the second lap sees the first
  g.poses[0] = truth[0];
  for (int i = 0; i + 1 < N; ++i) g.poses[i + 1] = g.poses[i] * g.edges[i].from_T_to;
  return g;
}

double MaxPositionError(const PoseGraph2d& g, const std::vector<SE2d>& truth) {
  double e = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    e = std::max(e, (g.poses.at(static_cast<int>(i)).translation - truth[i].translation).norm());
  }
  return e;
}

// Three vertices on a line, rotations consistent (all zero), translations not: odometry 1 m + 1 m
// against a direct 2.3 m. With unit information the geodesic and chordal costs are both the
// linear least squares (t1 - 1)^2 + (t2 - t1 - 1)^2 + (t2 - 2.3)^2, t0 = 0, whose minimiser is
// t1 = 1.1, t2 = 2.2 (each residual 0.1, Ceres cost 3 * 0.01 / 2 = 0.015).
TEST(PoseGraph2d, LineWithInconsistentLoopHasTheLinearLeastSquaresAnswer) {
  for (const PoseGraphCost cost : {PoseGraphCost::kGeodesic, PoseGraphCost::kChordal}) {
    SCOPED_TRACE(ToString(cost));
    PoseGraph2d g;
    g.edges.push_back({0, 1, SE2d(1, 0, 0), Eigen::Matrix3d::Identity()});
    g.edges.push_back({1, 2, SE2d(1, 0, 0), Eigen::Matrix3d::Identity()});
    g.edges.push_back({0, 2, SE2d(2.3, 0, 0), Eigen::Matrix3d::Identity()});
    PoseGraphOptimizerOptions o;
    o.cost = cost;
    // The chordal weights: tau = 2 / tr(I_tt^-1) = 1, kappa = 1: the same translation terms.
    const PoseGraphSummary s = OptimizePoseGraph(o, &g);
    EXPECT_EQ(s.initialization, "chordal");  // no vertex poses
    EXPECT_TRUE(s.converged);
    EXPECT_NEAR(g.poses.at(1).translation.x(), 1.1, 1e-9);
    EXPECT_NEAR(g.poses.at(2).translation.x(), 2.2, 1e-9);
    EXPECT_NEAR(g.poses.at(2).translation.y(), 0.0, 1e-9);
    EXPECT_NEAR(g.poses.at(2).angle, 0.0, 1e-9);
    EXPECT_NEAR(s.final_cost, 0.015, 1e-10);
    EXPECT_NEAR(SeSyncObjective(g, g.poses), 0.03, 1e-10);
  }
}

// A square loop whose four turns each measure 90 deg + 0.04 rad (the loop does not close by
// 0.16 rad) and no translation: the geodesic cost 1/2 sum Wrap(theta_{k+1} - theta_k - pi/2 -
// 0.04)^2 around the loop is minimised by turns of exactly 90 deg, each residual -0.04 (cost
// 0.0032). (The wrapped cost has other local minima, one per winding number w: residuals
// (-0.16 + 2 pi w) / 4; a start far from the answer can end in one, so both starts here are
// near it: a perturbed given start and the chordal one.)
TEST(PoseGraph2d, SquareLoopOfTurnsSpreadsTheClosureErrorEvenly) {
  PoseGraph2d g0;
  for (int k = 0; k < 4; ++k) {
    g0.edges.push_back({k, (k + 1) % 4, SE2d(0, 0, kPi / 2 + 0.04), Eigen::Matrix3d::Identity()});
    g0.poses[k] = SE2d(0.01 * k, 0, k * kPi / 2 + 0.3 * std::sin(k));
  }
  for (const auto init : {PoseGraphInitialization::kGiven, PoseGraphInitialization::kChordal}) {
    SCOPED_TRACE(ToString(init));
    PoseGraph2d g = g0;
    PoseGraphOptimizerOptions o;
    o.initialization = init;
    const PoseGraphSummary s = OptimizePoseGraph(o, &g);
    EXPECT_TRUE(s.converged);
    for (int k = 0; k < 4; ++k) {
      // Ceres stops at a relative decrease of 1e-12: ~1e-8 rad from the minimiser.
      EXPECT_NEAR(factors::WrapAngle(g.poses.at(k).angle - k * kPi / 2), 0.0, 1e-7) << k;
      EXPECT_LT(g.poses.at(k).translation.norm(), 1e-9) << k;
    }
    EXPECT_NEAR(s.final_cost, 4 * 0.04 * 0.04 / 2, 1e-14);
  }
}

TEST(PoseGraph2d, ChordalInitialisationIsExactOnANoiseFreeGraph) {
  std::mt19937 rng(3);
  const std::vector<SE2d> truth = CircleTrajectory(60);
  PoseGraph2d g = NoisyGraph(truth, 1e-12, 1e-12, rng);
  for (auto& e : g.edges) e.information = Eigen::Matrix3d::Identity();
  g.poses.clear();
  const std::map<int, SE2d> poses = ChordalInitialization(g);
  // The anchor (vertex 0) sits at the origin.
  for (int i = 0; i < 60; ++i) {
    const SE2d expected = truth[0].Inverse() * truth[i];
    EXPECT_LT((poses.at(i).translation - expected.translation).norm(), 1e-8) << i;
    EXPECT_NEAR(factors::WrapAngle(poses.at(i).angle - expected.angle), 0.0, 1e-10) << i;
  }
  EXPECT_LT(SeSyncObjective(g, poses), 1e-12);
}

TEST(PoseGraph2d, ReducesErrorOnNoisyLoopsWithEitherCostAndStart) {
  std::mt19937 rng(21);
  const std::vector<SE2d> truth = CircleTrajectory(100);
  const PoseGraph2d g0 = NoisyGraph(truth, 0.03, 0.01, rng);
  const double before = MaxPositionError(g0, truth);
  for (const PoseGraphCost cost : {PoseGraphCost::kGeodesic, PoseGraphCost::kChordal}) {
    SCOPED_TRACE(ToString(cost));
    PoseGraph2d given = g0, chordal = g0;
    PoseGraphOptimizerOptions o;
    o.cost = cost;
    o.initialization = PoseGraphInitialization::kGiven;
    const PoseGraphSummary a = OptimizePoseGraph(o, &given);
    o.initialization = PoseGraphInitialization::kChordal;
    const PoseGraphSummary b = OptimizePoseGraph(o, &chordal);
    std::printf("%s: max position error %.4f m -> %.4f m, cost %.4f (given) %.4f (chordal)\n",
                ToString(cost), before, MaxPositionError(given, truth), a.final_cost, b.final_cost);
    EXPECT_TRUE(a.converged);
    EXPECT_TRUE(b.converged);
    EXPECT_NEAR(a.final_cost, b.final_cost, 1e-7 * a.final_cost);
    // The chordal cost weighs rotations twice as much as the geodesic one does (|R_a - R_b|_F^2 ~
    // 2 angle^2), which the simulated noise does not: a little less accurate.
    EXPECT_LT(MaxPositionError(given, truth),
              (cost == PoseGraphCost::kGeodesic ? 0.3 : 0.35) * before);
    if (cost == PoseGraphCost::kGeodesic) {
      // Chi-square with 3 (m - n) dofs at the optimum: 2 cost / dofs ~ 1.
      const double dofs = 3.0 * (g0.edges.size() - (truth.size() - 1));
      EXPECT_NEAR(2.0 * a.final_cost / dofs, 1.0, 0.35);
    } else {
      EXPECT_NEAR(2.0 * b.final_cost, SeSyncObjective(chordal, chordal.poses), 1e-9 * b.final_cost);
    }
  }
}

TEST(PoseGraph2d, LevenbergMarquardtAndDoglegAgree) {
  std::mt19937 rng(8);
  const PoseGraph2d g0 = NoisyGraph(CircleTrajectory(60), 0.05, 0.02, rng);
  for (const PoseGraphCost cost : {PoseGraphCost::kGeodesic, PoseGraphCost::kChordal}) {
    PoseGraph2d lm = g0, dl = g0;
    PoseGraphOptimizerOptions o;
    o.cost = cost;
    const double f_lm = OptimizePoseGraph(o, &lm).final_cost;
    o.strategy = ceres::DOGLEG;
    const double f_dl = OptimizePoseGraph(o, &dl).final_cost;
    EXPECT_NEAR(f_lm, f_dl, 1e-6 * f_lm) << ToString(cost);
  }
}

TEST(PoseGraph2d, FixedVerticesKeepTheirPoses) {
  std::mt19937 rng(5);
  const std::vector<SE2d> truth = CircleTrajectory(40);
  PoseGraph2d g = NoisyGraph(truth, 0.05, 0.02, rng);
  g.fixed = {3, 20};
  g.poses[20] = truth[20];
  const SE2d p3 = g.poses.at(3);
  for (const auto init : {PoseGraphInitialization::kGiven, PoseGraphInitialization::kChordal}) {
    PoseGraph2d h = g;
    PoseGraphOptimizerOptions o;
    o.initialization = init;
    const PoseGraphSummary s = OptimizePoseGraph(o, &h);
    EXPECT_TRUE(s.converged);
    EXPECT_EQ(h.poses.at(3).translation, p3.translation) << ToString(init);
    EXPECT_EQ(h.poses.at(3).angle, p3.angle);
    EXPECT_EQ(h.poses.at(20).translation, truth[20].translation);
    EXPECT_NE(h.poses.at(5).translation, g.poses.at(5).translation);
  }
}

TEST(PoseGraph2d, BadGraphsAreRejected) {
  PoseGraph2d g;
  g.edges.push_back({0, 1, SE2d(1, 0, 0), Eigen::Matrix3d::Identity()});
  g.edges.push_back({2, 3, SE2d(1, 0, 0), Eigen::Matrix3d::Identity()});
  EXPECT_THROW(OptimizePoseGraph({}, &g), std::invalid_argument);  // 2, 3 not connected to 0
  g.edges.pop_back();
  g.edges[0].information(2, 2) = -1.0;
  EXPECT_THROW(g.Check(), std::invalid_argument);
  g.edges[0].information(2, 2) = 1.0;
  g.edges[0].to = 0;
  EXPECT_THROW(g.Check(), std::invalid_argument);
  g.edges[0].to = 1;
  PoseGraphOptimizerOptions o;
  o.initialization = PoseGraphInitialization::kGiven;
  EXPECT_THROW(OptimizePoseGraph(o, &g), std::invalid_argument);  // no poses given
  o = {};
  o.anchor_id = 7;
  EXPECT_THROW(OptimizePoseGraph(o, &g), std::invalid_argument);
}

// SE-Sync's certified optima (SOURCE.md: Rosen et al., IJRR 2019, Table 1, 4 significant digits)
// of the shared 2D graphs, on SE-Sync's objective, from the chordal start: within 0.1 % (the
// acceptance of issue 17). `capped_iterations` caps ais2klinik's slow tail: the chordal cost is
// within 0.01 % of the optimum after 20 iterations but creeps on for hundreds more, so there
// the test asks for the objective, not for Ceres' convergence.
// capped: stop at `max_iterations` without asking for convergence.
void ExpectPublishedOptimum(const std::string& file, double published, int capped_iterations = 0) {
  CAIRN_REQUIRE_DATA(path, "pose_graph_benchmarks_sesync/" + file);
  G2oGraph read = ReadG2oGraph(path);
  ASSERT_EQ(read.dimension, 2);
  PoseGraph2d& g = read.graph_2d;
  PoseGraphOptimizerOptions o;
  o.cost = PoseGraphCost::kChordal;
  o.initialization = PoseGraphInitialization::kChordal;
  o.function_tolerance = 1e-8;
  o.gradient_tolerance = 1e-8;
  o.parameter_tolerance = 1e-8;
  if (capped_iterations > 0) o.max_iterations = capped_iterations;
  const PoseGraphSummary s = OptimizePoseGraph(o, &g);
  const double objective = SeSyncObjective(g, g.poses);
  std::printf(
      "%s: %zu vertices, %zu edges, SE-Sync objective %.6g (published %.4g), %d iterations\n",
      file.c_str(), g.poses.size(), g.edges.size(), objective, published, s.iterations);
  if (capped_iterations == 0) EXPECT_TRUE(s.converged);
  EXPECT_NEAR(objective, published, 1e-3 * published);
}

TEST(PoseGraph2dRealData, ManhattanReachesThePublishedOptimum) {
  ExpectPublishedOptimum("manhattan.g2o", 6.432e3);
}

TEST(PoseGraph2dRealData, Ais2klinikReachesThePublishedOptimum) {
  ExpectPublishedOptimum("ais2klinik.g2o", 1.885e2, 30);
}

TEST(PoseGraph2dRealData, IntelReachesThePublishedOptimum) {
  ExpectPublishedOptimum("intel.g2o", 5.235e1);
}

TEST(PoseGraph2dRealData, CsailReachesThePublishedOptimum) {
  ExpectPublishedOptimum("CSAIL.g2o", 3.170e1);
}

}  // namespace
}  // namespace cairn::backend
