// IMU preintegration and IMU factor micro-benchmarks.
//   BM_ImuPreintegration_Sample: one Integrate() step (checks, deltas, 9x9 covariance, bias
//     Jacobians, stored sample), Reset() every 200 samples as a long-lived front-end would do.
//   BM_ImuFactor_Analytic / BM_ImuFactor_AutoDiff: Evaluate with residuals and all six Jacobians,
//     unwhitened, for a 0.5 s preintegration.
#include <cmath>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "cairn/factors/imu_factor.h"

namespace cairn::factors {
namespace {

Eigen::Vector3d Gyro(int k) {
  return {0.3 * std::sin(0.01 * k), -0.2, 0.5 + 0.1 * std::cos(0.02 * k)};
}
Eigen::Vector3d Accel(int k) { return {0.5, -0.3 * std::sin(0.03 * k), 9.7}; }

void BM_ImuPreintegration_Sample(benchmark::State& state) {
  constexpr int kBatch = 200;  // 1 s at 200 Hz, then Reset() (keeps the sample buffer)
  constexpr double kDt = 0.005;
  std::vector<Eigen::Vector3d> gyro(kBatch), accel(kBatch);
  for (int k = 0; k < kBatch; ++k) {
    gyro[k] = Gyro(k);
    accel[k] = Accel(k);
  }
  ImuBias bias;
  bias.gyro = Eigen::Vector3d(0.01, -0.02, 0.03);
  ImuPreintegration p(ImuNoise(), bias);
  p.Reserve(kBatch);
  int k = 0;
  for (auto _ : state) {
    if (k == kBatch) {
      p.Reset(bias);
      k = 0;
    }
    p.Integrate(k * kDt, (k + 1) * kDt, gyro[k], accel[k]);
    ++k;
    benchmark::DoNotOptimize(p.DeltaP().data());
  }
}
BENCHMARK(BM_ImuPreintegration_Sample);

struct FactorFixture {
  ImuPreintegration preintegration;
  std::vector<std::vector<double>> parameters;
  std::vector<const double*> parameter_ptrs;
  std::vector<std::vector<double>> jacobians;
  std::vector<double*> jacobian_ptrs;
  double residuals[15];

  FactorFixture() {
    ImuBias bias;
    bias.gyro = Eigen::Vector3d(0.01, -0.02, 0.03);
    bias.accel = Eigen::Vector3d(0.1, 0.0, -0.1);
    preintegration = ImuPreintegration(ImuNoise(), bias);
    for (int k = 0; k < 100; ++k)
      preintegration.Integrate(k * 0.005, (k + 1) * 0.005, Gyro(k), Accel(k));
    NavState i;
    i.world_from_body = SE3d(SO3d::Exp(Eigen::Vector3d(0.1, 0.2, -0.3)), Eigen::Vector3d(1, 2, 3));
    i.velocity = Eigen::Vector3d(0.5, -0.2, 0.1);
    const NavState j = preintegration.Predict(i, DefaultGravity());
    std::vector<double> pose_i(7), pose_j(7);
    i.world_from_body.ToData(pose_i.data());
    j.world_from_body.ToData(pose_j.data());
    pose_j[4] += 0.01;  // a non-zero residual
    const std::vector<double> bias_i = {0.012, -0.021, 0.03, 0.11, 0.01, -0.09};
    parameters = {pose_i, {i.velocity.x(), i.velocity.y(), i.velocity.z()}, bias_i,
                  pose_j, {j.velocity.x(), j.velocity.y(), j.velocity.z()}, bias_i};
    for (const auto& b : parameters) {
      parameter_ptrs.push_back(b.data());
      jacobians.emplace_back(15 * b.size());
    }
    for (auto& j : jacobians) jacobian_ptrs.push_back(j.data());
  }
};

void RunFactor(benchmark::State& state, const ceres::CostFunction& cost, FactorFixture& f) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        cost.Evaluate(f.parameter_ptrs.data(), f.residuals, f.jacobian_ptrs.data()));
    benchmark::ClobberMemory();
  }
}

void BM_ImuFactor_Analytic(benchmark::State& state) {
  FactorFixture f;
  const ImuCostFunction cost(f.preintegration);
  RunFactor(state, cost, f);
}
BENCHMARK(BM_ImuFactor_Analytic);

void BM_ImuFactor_AutoDiff(benchmark::State& state) {
  FactorFixture f;
  const std::unique_ptr<ceres::CostFunction> cost = ImuFactor::Create(f.preintegration);
  RunFactor(state, *cost, f);
}
BENCHMARK(BM_ImuFactor_AutoDiff);

}  // namespace
}  // namespace cairn::factors
