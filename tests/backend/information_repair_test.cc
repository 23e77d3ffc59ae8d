// Information repair policies of the g2o reader (g2o_io.h), on single matrices and on a
// generated 3D pose graph whose information blocks are indefinite although their translation and
// rotation blocks are positive definite (the case of SE-Sync's cubicle.g2o).
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "cairn/backend/g2o_io.h"
#include "cairn/backend/pose_graph_optimizer.h"

namespace cairn::backend {
namespace {

using factors::SE3d;
using factors::SO3d;
constexpr InformationRepair kPolicies[] = {InformationRepair::kDropCrossBlocks,
                                           InformationRepair::kIsotropic,
                                           InformationRepair::kNearestPositiveDefinite};

G2oReadOptions Policy(InformationRepair repair) {
  G2oReadOptions o;
  o.information_repair = repair;
  return o;
}

// diag(a, a, a, b, b, b) plus cross blocks c R (R a rotation): indefinite when c > sqrt(a b).
Matrix6d CrossCoupled(double a, double b, double c, const Eigen::Matrix3d& R) {
  Matrix6d m = Matrix6d::Zero();
  m.topLeftCorner<3, 3>() = a * Eigen::Matrix3d::Identity();
  m.bottomRightCorner<3, 3>() = b * Eigen::Matrix3d::Identity();
  m.topRightCorner<3, 3>() = c * R;
  m.bottomLeftCorner<3, 3>() = c * R.transpose();
  return m;
}

TEST(InformationRepair, EachPolicyMakesAnIndefiniteMatrixPositiveDefinite) {
  Matrix6d info = CrossCoupled(100.0, 400.0, 250.0, SO3d::Exp({0.3, -0.2, 0.5}).Matrix());
  info(0, 1) = info(1, 0) = 20.0;  // an anisotropic translation block
  ASSERT_FALSE(IsPositiveDefinite(info));
  ASSERT_TRUE(IsPositiveDefinite(info.topLeftCorner<3, 3>()));
  EXPECT_THROW(RepairInformation(info, Policy(InformationRepair::kNone)), std::invalid_argument);

  const Matrix6d drop = RepairInformation(info, Policy(InformationRepair::kDropCrossBlocks));
  EXPECT_TRUE(IsPositiveDefinite(drop));
  EXPECT_EQ((drop.topLeftCorner<3, 3>()), (info.topLeftCorner<3, 3>()));
  EXPECT_EQ((drop.bottomRightCorner<3, 3>()), (info.bottomRightCorner<3, 3>()));
  EXPECT_EQ((drop.topRightCorner<3, 3>()), Eigen::Matrix3d::Zero());

  const Matrix6d iso = RepairInformation(info, Policy(InformationRepair::kIsotropic));
  EXPECT_TRUE(IsPositiveDefinite(iso));
  const double tau = 3.0 / info.topLeftCorner<3, 3>().inverse().trace();
  Matrix6d expected = Matrix6d::Zero();
  expected.diagonal() << tau, tau, tau, 400.0, 400.0, 400.0;
  EXPECT_TRUE(iso.isApprox(expected, 1e-14)) << iso;

  G2oReadOptions nearest = Policy(InformationRepair::kNearestPositiveDefinite);
  const Matrix6d near = RepairInformation(info, nearest);
  EXPECT_TRUE(IsPositiveDefinite(near));
  EXPECT_LT((near - near.transpose()).norm(), 1e-12);
  // Eigenvalue clipping: the Frobenius distance is that of the clipped eigenvalues alone, and no
  // more than that of the other repairs.
  const Eigen::VectorXd lambda = Eigen::SelfAdjointEigenSolver<Matrix6d>(info).eigenvalues();
  const double floor = nearest.min_eigenvalue_ratio * lambda.maxCoeff();
  double distance2 = 0.0;
  for (int k = 0; k < 6; ++k) distance2 += std::pow(std::max(0.0, floor - lambda(k)), 2);
  EXPECT_NEAR((near - info).norm(), std::sqrt(distance2), 1e-9 * info.norm());
  EXPECT_LE((near - info).norm(), (drop - info).norm());
  const Eigen::VectorXd repaired = Eigen::SelfAdjointEigenSolver<Matrix6d>(near).eigenvalues();
  EXPECT_GE(repaired.minCoeff(), floor * (1 - 1e-9));
}

TEST(InformationRepair, PositiveDefiniteMatricesAreKeptAndBadBlocksNamed) {
  const Matrix6d pd = CrossCoupled(100.0, 400.0, 150.0, Eigen::Matrix3d::Identity());
  for (const InformationRepair policy : kPolicies) {
    EXPECT_EQ(RepairInformation(pd, Policy(policy)), pd) << ToString(policy);
  }
  Matrix6d bad_rotation = Matrix6d::Identity();
  bad_rotation(4, 4) = -1.0;
  for (const InformationRepair policy :
       {InformationRepair::kDropCrossBlocks, InformationRepair::kIsotropic}) {
    try {
      RepairInformation(bad_rotation, Policy(policy));
      FAIL() << ToString(policy);
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), testing::HasSubstr("rotation block"));
    }
  }
  EXPECT_TRUE(IsPositiveDefinite(
      RepairInformation(bad_rotation, Policy(InformationRepair::kNearestPositiveDefinite))));
  EXPECT_THROW(RepairInformation(Matrix6d(-Matrix6d::Identity()),
                                 Policy(InformationRepair::kNearestPositiveDefinite)),
               std::invalid_argument);
  // 2D: translation 2x2, rotation 1x1; isotropic keeps kappa = I33 and tau = 2 / tr(I_tt^-1).
  Eigen::Matrix3d info2;
  info2 << 10, 2, 30, 2, 20, 10, 30, 10, 40;
  ASSERT_FALSE(IsPositiveDefinite(info2));
  const Eigen::Matrix3d iso2 = RepairInformation(info2, Policy(InformationRepair::kIsotropic));
  const double tau2 = 2.0 / info2.topLeftCorner<2, 2>().inverse().trace();
  EXPECT_TRUE(iso2.isApprox(Eigen::Vector3d(tau2, tau2, 40).asDiagonal().toDenseMatrix(), 1e-14));
  for (const InformationRepair policy : kPolicies) {
    EXPECT_TRUE(IsPositiveDefinite(RepairInformation(info2, Policy(policy)))) << ToString(policy);
  }
  G2oReadOptions o;
  o.min_eigenvalue_ratio = 0.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  EXPECT_EQ(InformationRepairFromString("nearest-pd"), InformationRepair::kNearestPositiveDefinite);
  EXPECT_THROW(InformationRepairFromString("clip"), std::invalid_argument);
}

// A noisy 3D loop (a helix over a circle) whose every third edge gets cross blocks that make its
// information indefinite; the diagonal blocks are those of the clean graph.
struct GeneratedGraph {
  PoseGraph clean;    // block-diagonal information
  PoseGraph coupled;  // the same with indefinite cross blocks on every third edge
  std::vector<SE3d> truth;
  int indefinite = 0;
};

GeneratedGraph MakeGraph(int n, std::mt19937& rng) {
  GeneratedGraph out;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    out.truth.emplace_back(
        SO3d::Exp({0.0, 0.1 * std::sin(a), a}),
        Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 0.3 * std::sin(2 * a)));
  }
  const double sigma_t = 0.02, sigma_r = 0.01;
  std::normal_distribution<double> noise(0.0, 1.0);
  const double a = 1.0 / (sigma_t * sigma_t), b = 1.0 / (sigma_r * sigma_r);
  auto add = [&](int i, int j) {
    const SE3d Z = out.truth[i].Inverse() * out.truth[j];
    const Eigen::Vector3d dt(noise(rng), noise(rng), noise(rng));
    const Eigen::Vector3d dr(noise(rng), noise(rng), noise(rng));
    const SE3d noisy(Z.rotation() * SO3d::Exp(sigma_r * dr), Z.translation() + sigma_t * dt);
    out.clean.edges.push_back({i, j, noisy, CrossCoupled(a, b, 0.0, Eigen::Matrix3d::Identity())});
    const bool couple = out.clean.edges.size() % 3 == 0;
    const double c = couple ? 1.3 * std::sqrt(a * b) : 0.0;
    out.coupled.edges.push_back({i, j, noisy, CrossCoupled(a, b, c, SO3d::Exp(dr).Matrix())});
    out.indefinite += couple ? 1 : 0;
  };
  for (int i = 0; i + 1 < n; ++i) add(i, i + 1);
  for (int i = 0; i + 12 < n; i += 5) add(i, i + 12);
  add(n - 1, 0);
  return out;
}

// Largest position error of `g` against the truth moved so that vertex 0 is at the origin (the
// chordal start's anchor).
double MaxPositionError(const PoseGraph& g, const std::vector<SE3d>& truth) {
  double e = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const SE3d expected = truth[0].Inverse() * truth[i];
    e = std::max(e,
                 (g.poses.at(static_cast<int>(i)).translation() - expected.translation()).norm());
  }
  return e;
}

class InformationRepairGraph : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("cairn_repair_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    std::mt19937 rng(41);
    graph_ = MakeGraph(60, rng);
    path_ = (dir_ / "coupled.g2o").string();
    WriteG2o(path_, graph_.coupled);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static PoseGraphSummary Optimize(PoseGraphCost cost, PoseGraph* g) {
    PoseGraphOptimizerOptions o;
    o.cost = cost;
    o.initialization = PoseGraphInitialization::kChordal;
    return OptimizePoseGraph(o, g);
  }

  std::filesystem::path dir_;
  std::string path_;
  GeneratedGraph graph_;
};

TEST_F(InformationRepairGraph, DefaultIsAnErrorNamingTheFirstLineAndTheCount) {
  const int edges = static_cast<int>(graph_.coupled.edges.size());
  ASSERT_GT(graph_.indefinite, 10);
  try {
    ReadG2oGraph(path_);
    FAIL();
  } catch (const G2oError& e) {
    // No VERTEX lines: the third edge is line 3.
    EXPECT_THAT(e.what(), testing::HasSubstr(path_ + ":3: information matrix of edge 2 -> 3"));
    EXPECT_THAT(e.what(), testing::HasSubstr("(" + std::to_string(graph_.indefinite) + " of " +
                                             std::to_string(edges) + " edges)"));
  }
  EXPECT_THROW(graph_.coupled.Check(), std::invalid_argument);
}

TEST_F(InformationRepairGraph, RepairedGraphsArePositiveDefiniteAndReachTheOptimum) {
  PoseGraph clean = graph_.clean;
  Optimize(PoseGraphCost::kChordal, &clean);
  const double clean_objective = SeSyncObjective(clean, clean.poses);
  PoseGraph clean_geodesic = graph_.clean;
  const double clean_geodesic_cost = Optimize(PoseGraphCost::kGeodesic, &clean_geodesic).final_cost;
  for (const InformationRepair policy : kPolicies) {
    SCOPED_TRACE(ToString(policy));
    G2oGraph read = ReadG2oGraph(path_, Policy(policy));
    EXPECT_EQ(read.not_positive_definite, graph_.indefinite);
    EXPECT_EQ(read.repaired, graph_.indefinite);
    EXPECT_EQ(read.repair, policy);
    PoseGraph& g = read.graph_3d;
    for (const PoseGraphEdge& e : g.edges) ASSERT_TRUE(IsPositiveDefinite(e.information));
    EXPECT_NO_THROW(g.Check());

    PoseGraph chordal = g;
    const PoseGraphSummary s = Optimize(PoseGraphCost::kChordal, &chordal);
    EXPECT_TRUE(s.converged);
    const double objective = SeSyncObjective(chordal, chordal.poses);
    std::printf("%s: SE-Sync objective %.9g (clean graph %.9g)\n", ToString(policy), objective,
                clean_objective);
    if (policy != InformationRepair::kNearestPositiveDefinite) {
      // Both keep SE-Sync's weights: the same objective, the same optimum.
      EXPECT_NEAR(objective, clean_objective, 1e-8 * clean_objective);
    }
    // The optimum of the repaired geodesic cost: the same from both starts, and no further
    // decrease from it.
    PoseGraph given = g, chordal_start = g;
    given.poses = chordal.poses;
    PoseGraphOptimizerOptions o;
    o.initialization = PoseGraphInitialization::kGiven;
    const PoseGraphSummary a = OptimizePoseGraph(o, &given);
    const PoseGraphSummary b = Optimize(PoseGraphCost::kGeodesic, &chordal_start);
    EXPECT_TRUE(a.converged);
    EXPECT_TRUE(b.converged);
    EXPECT_NEAR(a.final_cost, b.final_cost, 1e-7 * b.final_cost);
    const PoseGraphSummary again = OptimizePoseGraph(o, &given);
    EXPECT_GE(again.final_cost, a.final_cost * (1 - 1e-9));
    if (policy == InformationRepair::kDropCrossBlocks) {
      EXPECT_NEAR(b.final_cost, clean_geodesic_cost, 1e-7 * clean_geodesic_cost);
    }
    // Near the truth: the chordal optimum for every policy; the geodesic one where the repaired
    // matrices are the noise model's (nearest-pd keeps the cross blocks' strong coupling, which
    // the simulated noise does not follow).
    EXPECT_LT(MaxPositionError(chordal, graph_.truth), 0.2);
    if (policy != InformationRepair::kNearestPositiveDefinite) {
      EXPECT_LT(MaxPositionError(chordal_start, graph_.truth), 0.2);
    }
  }
}

}  // namespace
}  // namespace cairn::backend
