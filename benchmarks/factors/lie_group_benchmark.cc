// Micro benchmarks of the Lie groups (so3.h, se3.h, sim3.h): Exp/Log with and without their
// Jacobians (Sim3's right Jacobian is a series), composition and action with Jacobians, and Sim3::W
// in its small- and large-angle branches.
#include <benchmark/benchmark.h>

#include "cairn/factors/sim3.h"

namespace cairn::factors {
namespace {

Eigen::Matrix<double, 6, 1> Twist() {
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6;
  return xi;
}

Eigen::Matrix<double, 7, 1> SimTwist() {
  Eigen::Matrix<double, 7, 1> xi;
  xi << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.2;
  return xi;
}

void BM_SO3_ExpLog(benchmark::State& state) {
  Eigen::Vector3d phi(0.4, -0.5, 0.6);
  for (auto _ : state) {
    benchmark::DoNotOptimize(phi = SO3d::Exp(phi).Log());
  }
}
BENCHMARK(BM_SO3_ExpLog);

void BM_SE3_ExpLog(benchmark::State& state) {
  Eigen::Matrix<double, 6, 1> xi = Twist();
  for (auto _ : state) {
    const SE3d T = SE3d::Exp(xi);
    benchmark::DoNotOptimize(xi = T.Log());
  }
}
BENCHMARK(BM_SE3_ExpLog);

void BM_SE3_ExpWithJacobian(benchmark::State& state) {
  const Eigen::Matrix<double, 6, 1> xi = Twist();
  Eigen::Matrix<double, 6, 6> J;
  for (auto _ : state) {
    benchmark::DoNotOptimize(xi);
    benchmark::DoNotOptimize(SE3d::Exp(xi, &J));
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_SE3_ExpWithJacobian);

void BM_SE3_LogWithJacobian(benchmark::State& state) {
  const SE3d T = SE3d::Exp(Twist());
  Eigen::Matrix<double, 6, 6> J;
  for (auto _ : state) {
    benchmark::DoNotOptimize(T);
    benchmark::DoNotOptimize(T.Log(&J));
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_SE3_LogWithJacobian);

void BM_SE3_ComposeWithJacobians(benchmark::State& state) {
  const SE3d a = SE3d::Exp(Twist());
  const SE3d b = SE3d::Exp(-0.5 * Twist());
  Eigen::Matrix<double, 6, 6> J_a, J_b;
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(a.Compose(b, &J_a, &J_b));
    benchmark::DoNotOptimize(J_a);
  }
}
BENCHMARK(BM_SE3_ComposeWithJacobians);

void BM_SE3_ActWithJacobians(benchmark::State& state) {
  const SE3d T = SE3d::Exp(Twist());
  const Eigen::Vector3d p(1.0, 2.0, 3.0);
  Eigen::Matrix<double, 3, 6> J_t;
  Eigen::Matrix3d J_p;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(T.Act(p, &J_t, &J_p));
    benchmark::DoNotOptimize(J_t);
  }
}
BENCHMARK(BM_SE3_ActWithJacobians);

void BM_Sim3_ExpLog(benchmark::State& state) {
  Eigen::Matrix<double, 7, 1> xi = SimTwist();
  for (auto _ : state) {
    const Sim3d S = Sim3d::Exp(xi);
    benchmark::DoNotOptimize(xi = S.Log());
  }
}
BENCHMARK(BM_Sim3_ExpLog);

void BM_Sim3_ExpWithJacobian(benchmark::State& state) {
  const Eigen::Matrix<double, 7, 1> xi = SimTwist();
  Eigen::Matrix<double, 7, 7> J;
  for (auto _ : state) {
    benchmark::DoNotOptimize(xi);
    benchmark::DoNotOptimize(Sim3d::Exp(xi, &J));
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_Sim3_ExpWithJacobian);

void BM_Sim3_ComposeWithJacobians(benchmark::State& state) {
  const Sim3d a = Sim3d::Exp(SimTwist());
  const Sim3d b = Sim3d::Exp(-0.5 * SimTwist());
  Eigen::Matrix<double, 7, 7> J_a, J_b;
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(a.Compose(b, &J_a, &J_b));
    benchmark::DoNotOptimize(J_a);
  }
}
BENCHMARK(BM_Sim3_ComposeWithJacobians);

void BM_Sim3_ActWithJacobians(benchmark::State& state) {
  const Sim3d S = Sim3d::Exp(SimTwist());
  const Eigen::Vector3d p(1.0, 2.0, 3.0);
  Eigen::Matrix<double, 3, 7> J_s;
  Eigen::Matrix3d J_p;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(S.Act(p, &J_s, &J_p));
    benchmark::DoNotOptimize(J_s);
  }
}
BENCHMARK(BM_Sim3_ActWithJacobians);

// Arg: 0 = small angle (Taylor branch, 7 moments), 1 = large angle (closed form).
void BM_Sim3_W(benchmark::State& state) {
  const Eigen::Vector3d phi =
      state.range(0) == 0 ? Eigen::Vector3d(1e-3, -2e-3, 3e-3) : Eigen::Vector3d(0.4, -0.5, 0.6);
  const double sigma = 0.2;
  for (auto _ : state) {
    benchmark::DoNotOptimize(phi);
    benchmark::DoNotOptimize(Sim3d::W(phi, sigma));
  }
}
BENCHMARK(BM_Sim3_W)->Arg(0)->Arg(1);

}  // namespace
}  // namespace cairn::factors
