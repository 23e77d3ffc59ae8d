#include "cairn/backend/pose_graph_optimizer.h"

#include <random>

#include <gtest/gtest.h>

#include "cairn/backend/g2o_io.h"
#include "common/jacobian_check.h"
#include "common/test_data.h"

namespace cairn::backend {
namespace {

using factors::SE3d;
using factors::Sim3d;
using factors::SO3d;

// Truth on a circle of radius 5 m, looking along the tangent.
std::vector<SE3d> CircleTrajectory(int n) {
  std::vector<SE3d> poses;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    poses.emplace_back(
        SO3d::Exp(Eigen::Vector3d(0, 0, a)),
        Eigen::Vector3d(5.0 * std::cos(a), 5.0 * std::sin(a), 0.1 * std::sin(3 * a)));
  }
  return poses;
}

// Odometry and loop edges measured with noise of the given sigmas; vertices from chaining odometry.
PoseGraph NoisyGraph(const std::vector<SE3d>& truth, double sigma_t, double sigma_r,
                     std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  auto noisy = [&](const SE3d& Z) {
    Eigen::Matrix<double, 6, 1> xi;
    xi << sigma_t * n(rng), sigma_t * n(rng), sigma_t * n(rng), sigma_r * n(rng), sigma_r * n(rng),
        sigma_r * n(rng);
    return SE3d(Z.rotation() * SO3d::Exp(xi.tail<3>()), Z.translation() + xi.head<3>());
  };
  PoseGraph g;
  Matrix6d info = Matrix6d::Identity();
  info.diagonal() << Eigen::Vector3d::Constant(1.0 / (sigma_t * sigma_t)),
      Eigen::Vector3d::Constant(1.0 / (sigma_r * sigma_r));
  const int N = static_cast<int>(truth.size());
  auto add = [&](int i, int j) {
    g.edges.push_back({i, j, noisy(truth[i].Inverse() * truth[j]), info});
  };
  for (int i = 0; i + 1 < N; ++i) add(i, i + 1);
  for (int i = 0; i + 10 < N; i += 7) add(i, i + 10);
  add(N - 1, 0);
  g.poses[0] = truth[0];
  for (int i = 0; i + 1 < N; ++i) g.poses[i + 1] = g.poses[i] * g.edges[i].from_T_to;
  return g;
}

double MaxPositionError(const PoseGraph& g, const std::vector<SE3d>& truth) {
  double e = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    e = std::max(e,
                 (g.poses.at(static_cast<int>(i)).translation() - truth[i].translation()).norm());
  }
  return e;
}

TEST(PoseGraphOptimizer, ReducesErrorOnNoisySyntheticLoop) {
  std::mt19937 rng(21);
  const std::vector<SE3d> truth = CircleTrajectory(80);
  PoseGraph g = NoisyGraph(truth, 0.02, 0.01, rng);
  const double before = MaxPositionError(g, truth);
  const PoseGraphSummary s = OptimizePoseGraph({}, &g);
  const double after = MaxPositionError(g, truth);
  std::printf("noisy loop: max position error %.4f m -> %.4f m, cost %.3f -> %.3f, %d iterations\n",
              before, after, s.initial_cost, s.final_cost, s.iterations);
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.initialization, "given");
  EXPECT_LT(s.final_cost, s.initial_cost);
  EXPECT_LT(after, 0.3 * before);
  // The whitened cost of 6 m residual dofs at the optimum: chi2 with 6 (m - n) dofs / 2.
  const double dofs = 6.0 * (g.edges.size() - (truth.size() - 1));
  EXPECT_NEAR(2.0 * s.final_cost / dofs, 1.0, 0.35);
}

// Issue 14 item 7: an edge whose residual overflows gives a non-finite cost; the summary says
// the solve is not usable and the graph keeps its given poses.
TEST(PoseGraphOptimizer, NonFiniteCostIsNotUsableAndKeepsThePoses) {
  std::mt19937 rng(5);
  const std::vector<SE3d> truth = CircleTrajectory(20);
  PoseGraph g = NoisyGraph(truth, 0.02, 0.01, rng);
  EXPECT_TRUE(OptimizePoseGraph({}, &g).usable);
  g.edges[3].from_T_to = SE3d(g.edges[3].from_T_to.rotation(), Eigen::Vector3d(1e200, 0, 0));
  const std::map<int, SE3d> before = g.poses;
  const PoseGraphSummary s = OptimizePoseGraph({}, &g);
  EXPECT_FALSE(s.usable) << s.ceres_report;
  for (const auto& [id, T] : before) {
    EXPECT_EQ(g.poses.at(id).translation(), T.translation()) << "vertex " << id;
  }
  Sim3PoseGraph sim3;
  for (const auto& [id, T] : before) sim3.poses[id] = factors::Sim3d(T);
  for (const PoseGraphEdge& e : g.edges) {
    sim3.edges.push_back(
        {e.from, e.to, factors::Sim3d(e.from_T_to), Eigen::Matrix<double, 7, 7>::Identity()});
  }
  EXPECT_FALSE(OptimizeSim3PoseGraph({}, &sim3).usable);
}

TEST(PoseGraphOptimizer, NoiseFreeGraphFromChordalInitialisationIsExact) {
  std::mt19937 rng(3);
  const std::vector<SE3d> truth = CircleTrajectory(40);
  PoseGraph g = NoisyGraph(truth, 1e-12, 1e-12, rng);
  for (auto& e : g.edges) e.information = Matrix6d::Identity();
  g.poses.clear();
  const PoseGraphSummary s = OptimizePoseGraph({}, &g);
  EXPECT_EQ(s.initialization, "chordal");
  // Without vertex poses the anchor (vertex 0) sits at the origin.
  std::vector<SE3d> relative;
  relative.reserve(truth.size());
  for (const SE3d& T : truth) relative.push_back(truth[0].Inverse() * T);
  EXPECT_LT(MaxPositionError(g, relative), 1e-8);
}

TEST(PoseGraphOptimizer, LevenbergMarquardtAndDoglegAgree) {
  std::mt19937 rng(8);
  const std::vector<SE3d> truth = CircleTrajectory(50);
  const PoseGraph g0 = NoisyGraph(truth, 0.05, 0.02, rng);
  for (const PoseGraphCost cost : {PoseGraphCost::kGeodesic, PoseGraphCost::kChordal}) {
    PoseGraph lm = g0, dl = g0;
    PoseGraphOptimizerOptions o;
    o.cost = cost;
    const double f_lm = OptimizePoseGraph(o, &lm).final_cost;
    o.strategy = ceres::DOGLEG;
    const double f_dl = OptimizePoseGraph(o, &dl).final_cost;
    EXPECT_NEAR(f_lm, f_dl, 1e-6 * f_lm) << ToString(cost);
  }
}

TEST(PoseGraphOptimizer, ChordalCostEqualsSeSyncObjective) {
  std::mt19937 rng(4);
  PoseGraph g = NoisyGraph(CircleTrajectory(30), 0.05, 0.02, rng);
  PoseGraphOptimizerOptions o;
  o.cost = PoseGraphCost::kChordal;
  const PoseGraphSummary s = OptimizePoseGraph(o, &g);
  EXPECT_NEAR(2.0 * s.final_cost, SeSyncObjective(g, g.poses), 1e-9 * s.final_cost);
}

TEST(PoseGraphOptimizer, OptionsAreChecked) {
  PoseGraphOptimizerOptions o;
  o.max_iterations = -1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = {};
  o.num_threads = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  EXPECT_THROW(PoseGraphCostFromString("foo"), std::invalid_argument);
  EXPECT_EQ(PoseGraphCostFromString("chordal"), PoseGraphCost::kChordal);
  EXPECT_EQ(PoseGraphInitializationFromString(ToString(PoseGraphInitialization::kChordal)),
            PoseGraphInitialization::kChordal);
  PoseGraph g;
  g.edges.push_back({0, 1, SE3d(), Matrix6d::Identity()});
  o = {};
  o.initialization = PoseGraphInitialization::kGiven;
  EXPECT_THROW(OptimizePoseGraph(o, &g), std::invalid_argument);
}

// Monocular loop closure: odometry claims the scale grows by 2 % per step (scale drift), the loop
// edge measures the true relative pose. The Sim(3) pose graph spreads the scale correction over
// the loop and pulls the drifted trajectory back onto the truth.
TEST(Sim3PoseGraph, RemovesInjectedScaleDrift) {
  const int N = 60;
  const std::vector<SE3d> truth = CircleTrajectory(N);
  Sim3PoseGraph g;
  Eigen::Matrix<double, 7, 7> info = Eigen::Matrix<double, 7, 7>::Identity() * 1e4;
  for (int i = 0; i + 1 < N; ++i) {
    const SE3d Z = truth[i].Inverse() * truth[i + 1];
    g.edges.push_back({i, i + 1, Sim3d(Z.rotation(), Z.translation(), 1.02), info});
  }
  const SE3d loop = truth[N - 1].Inverse() * truth[0];
  g.edges.push_back({N - 1, 0, Sim3d(loop), info});
  g.poses[0] = Sim3d(truth[0]);
  for (int i = 0; i + 1 < N; ++i) g.poses[i + 1] = g.poses[i] * g.edges[i].from_S_to;
  auto max_error = [&]() {
    double e = 0.0;
    for (int i = 0; i < N; ++i) {
      e = std::max(e, (g.poses.at(i).translation() - truth[i].translation()).norm());
    }
    return e;
  };
  const double before = max_error();
  const PoseGraphSummary s = OptimizeSim3PoseGraph({}, &g);
  const double after = max_error();
  std::printf("scale drift: max position error %.4f m -> %.4f m (%d iterations)\n", before, after,
              s.iterations);
  EXPECT_TRUE(s.converged);
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after, 0.05 * before);
  EXPECT_LT(after, 0.25);
}

TEST(PoseGraphOptimizerRealData, SeSyncGridsReachTheSameOptimumFromAnyStart) {
  CAIRN_REQUIRE_DATA(dir, "pose_graph_benchmarks_sesync");
  for (const char* name : {"tinyGrid3D.g2o", "smallGrid3D.g2o"}) {
    SCOPED_TRACE(name);
    const PoseGraph g0 = ReadG2o(dir + "/" + name);
    for (const PoseGraphCost cost : {PoseGraphCost::kGeodesic, PoseGraphCost::kChordal}) {
      PoseGraphOptimizerOptions o;
      o.cost = cost;
      PoseGraph given = g0, chordal = g0;
      o.initialization = PoseGraphInitialization::kGiven;
      const PoseGraphSummary a = OptimizePoseGraph(o, &given);
      o.initialization = PoseGraphInitialization::kChordal;
      const PoseGraphSummary b = OptimizePoseGraph(o, &chordal);
      std::printf("%s %s: final cost from given %.9g, from chordal %.9g; SE-Sync objective %.9g\n",
                  name, ToString(cost), a.final_cost, b.final_cost,
                  SeSyncObjective(chordal, chordal.poses));
      EXPECT_TRUE(a.converged);
      EXPECT_TRUE(b.converged);
      EXPECT_NEAR(a.final_cost, b.final_cost, 1e-6 * a.final_cost);
    }
  }
}

// SE-Sync's certified global optima (SOURCE.md: Rosen et al., IJRR 2019, Tables 1-2, given to 4
// significant digits) of the two 3D benchmark graphs small enough for a unit test, on SE-Sync's
// own objective (SeSyncObjective). From the chordal initialisation the local solver must land on
// that optimum: within half a unit of the last published digit (parking-garage reaches 1.26252,
// sphere2500 1687.01). kGeodesic has another objective and optimum: only kChordal is compared.
void ExpectPublishedOptimum(const std::string& file, double published, double half_last_digit) {
  CAIRN_REQUIRE_DATA(path, "pose_graph_benchmarks_sesync/" + file);
  PoseGraph g = ReadG2o(path);
  PoseGraphOptimizerOptions o;
  o.cost = PoseGraphCost::kChordal;
  o.initialization = PoseGraphInitialization::kChordal;
  // Stopping at a relative decrease of 1e-8 leaves the objective ~1e-8 relative above the
  // optimum, far inside the published rounding, at half the default's iterations.
  o.function_tolerance = 1e-8;
  o.gradient_tolerance = 1e-8;
  o.parameter_tolerance = 1e-8;
  const PoseGraphSummary s = OptimizePoseGraph(o, &g);
  const double objective = SeSyncObjective(g, g.poses);
  std::printf(
      "%s: %zu vertices, %zu edges, SE-Sync objective %.6g (published %.4g), %d iterations\n",
      file.c_str(), g.poses.size(), g.edges.size(), objective, published, s.iterations);
  EXPECT_TRUE(s.converged);
  EXPECT_NEAR(objective, published, half_last_digit);
}

TEST(PoseGraphOptimizerRealData, ParkingGarageReachesThePublishedOptimum) {
  ExpectPublishedOptimum("parking-garage.g2o", 1.263, 5e-4);
}

TEST(PoseGraphOptimizerRealData, Sphere2500ReachesThePublishedOptimum) {
  ExpectPublishedOptimum("sphere2500.g2o", 1.687e3, 0.5);
}

}  // namespace
}  // namespace cairn::backend
