// Analytic vs autodiff evaluation of the pose-level residuals: each benchmark calls Evaluate with
// residuals and every Jacobian requested, at a fixed generic state.
#include <cmath>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "cairn/factors/marginalization_prior_factor.h"
#include "cairn/factors/pose_prior_factor.h"
#include "cairn/factors/relative_pose_factors.h"

namespace cairn::factors {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

SE3d PoseA() { return SE3d::Exp((Vector6d() << 0.3, -1.2, 2.0, 0.4, -0.5, 0.6).finished()); }
SE3d PoseB() { return SE3d::Exp((Vector6d() << -1.0, 0.7, 0.4, -0.2, 0.9, 0.3).finished()); }
Sim3d SimA() { return Sim3d(PoseA().rotation(), PoseA().translation(), 1.3); }
Sim3d SimB() { return Sim3d(PoseB().rotation(), PoseB().translation(), 0.8); }
// A measurement that the state misses by a generic error.
SE3d Measured() {
  return PoseA().Inverse() * PoseB() *
         SE3d::Exp((Vector6d() << 0.05, -0.02, 0.03, 0.02, 0.01, -0.03).finished());
}

std::vector<double> Data(const SE3d& T) {
  std::vector<double> v(7);
  T.ToData(v.data());
  return v;
}
std::vector<double> Data(const Sim3d& S) {
  std::vector<double> v(8);
  S.ToData(v.data());
  return v;
}

// Evaluates `cost` with all Jacobians at `blocks` in a loop.
void RunEvaluate(benchmark::State& state, const ceres::CostFunction& cost,
                 const std::vector<std::vector<double>>& blocks) {
  std::vector<const double*> params;
  std::vector<std::vector<double>> jacobian_storage;
  params.reserve(blocks.size());
  jacobian_storage.reserve(blocks.size());
  for (const std::vector<double>& block : blocks) {
    params.push_back(block.data());
    jacobian_storage.emplace_back(cost.num_residuals() * block.size());
  }
  std::vector<double*> jacobians;
  jacobians.reserve(jacobian_storage.size());
  for (auto& j : jacobian_storage) jacobians.push_back(j.data());
  std::vector<double> residuals(cost.num_residuals());
  for (auto _ : state) {
    const bool ok = cost.Evaluate(params.data(), residuals.data(), jacobians.data());
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(residuals.data());
    benchmark::DoNotOptimize(jacobians.data());
    benchmark::ClobberMemory();
  }
}

// ---- Relative SE(3) / Sim(3)
// ---------------------------------------------------------------------

void BM_RelativeSE3_Analytic(benchmark::State& state) {
  const RelativeSE3CostFunction cost(Measured());
  RunEvaluate(state, cost, {Data(PoseA()), Data(PoseB())});
}
BENCHMARK(BM_RelativeSE3_Analytic);

void BM_RelativeSE3_AutoDiff(benchmark::State& state) {
  const auto cost = RelativeSE3Factor::Create(Measured());
  RunEvaluate(state, *cost, {Data(PoseA()), Data(PoseB())});
}
BENCHMARK(BM_RelativeSE3_AutoDiff);

Sim3d MeasuredSim3() { return Sim3d(Measured().rotation(), Measured().translation(), 0.7); }

void BM_RelativeSim3_Analytic(benchmark::State& state) {
  const RelativeSim3CostFunction cost(MeasuredSim3());
  RunEvaluate(state, cost, {Data(SimA()), Data(SimB())});
}
BENCHMARK(BM_RelativeSim3_Analytic);

void BM_RelativeSim3_AutoDiff(benchmark::State& state) {
  const auto cost = RelativeSim3Factor::Create(MeasuredSim3());
  RunEvaluate(state, *cost, {Data(SimA()), Data(SimB())});
}
BENCHMARK(BM_RelativeSim3_AutoDiff);

// ---- Pose priors
// ---------------------------------------------------------------------------------

void BM_PosePrior_Analytic(benchmark::State& state) {
  const SE3PriorCostFunction cost(PoseB());
  RunEvaluate(state, cost, {Data(PoseA())});
}
BENCHMARK(BM_PosePrior_Analytic);

void BM_PosePrior_AutoDiff(benchmark::State& state) {
  const auto cost = SE3PriorFactor::Create(PoseB());
  RunEvaluate(state, *cost, {Data(PoseA())});
}
BENCHMARK(BM_PosePrior_AutoDiff);

void BM_Sim3Prior_Analytic(benchmark::State& state) {
  const Sim3PriorCostFunction cost(SimB());
  RunEvaluate(state, cost, {Data(SimA())});
}
BENCHMARK(BM_Sim3Prior_Analytic);

void BM_Sim3Prior_AutoDiff(benchmark::State& state) {
  const auto cost = Sim3PriorFactor::Create(SimB());
  RunEvaluate(state, *cost, {Data(SimA())});
}
BENCHMARK(BM_Sim3Prior_AutoDiff);

// ---- Marginalisation prior
// -----------------------------------------------------------------------

// A typical visual-inertial window remainder: two SE(3) poses and a 9-D speed-and-bias block
// (21 tangent dimensions, full rank), linearised at (PoseB, PoseA, 0), evaluated at
// (PoseA, PoseB, 0.1).
MarginalizationPrior MakePrior() {
  const int n = 6 + 6 + 9;
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = std::sin(1.0 + i * n + j);
  const Eigen::MatrixXd H = A.transpose() * A + Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b(i) = std::cos(0.5 * i);
  return MarginalizationPrior::FromInformation(
      H, b,
      {MarginalizationBlock::SE3Pose(PoseB()), MarginalizationBlock::SE3Pose(PoseA()),
       MarginalizationBlock::Euclidean(Eigen::VectorXd::Zero(9))});
}

std::vector<std::vector<double>> PriorState() {
  return {Data(PoseA()), Data(PoseB()), std::vector<double>(9, 0.1)};
}

void BM_MarginalizationPrior_Analytic(benchmark::State& state) {
  const MarginalizationPriorCostFunction cost(MakePrior());
  RunEvaluate(state, cost, PriorState());
}
BENCHMARK(BM_MarginalizationPrior_Analytic);

void BM_MarginalizationPrior_AutoDiff(benchmark::State& state) {
  const auto cost = MarginalizationPriorFactor::Create(MakePrior());
  RunEvaluate(state, *cost, PriorState());
}
BENCHMARK(BM_MarginalizationPrior_AutoDiff);

}  // namespace
}  // namespace cairn::factors
