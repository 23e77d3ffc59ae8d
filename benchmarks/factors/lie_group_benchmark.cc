#include <benchmark/benchmark.h>

#include "cairn/factors/sim3.h"

namespace cairn::factors {
namespace {

void BM_SE3_ExpLog(benchmark::State& state) {
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6;
  for (auto _ : state) {
    const SE3d T = SE3d::Exp(xi);
    benchmark::DoNotOptimize(xi = T.Log());
  }
}
BENCHMARK(BM_SE3_ExpLog);

void BM_Sim3_ExpLog(benchmark::State& state) {
  Eigen::Matrix<double, 7, 1> xi;
  xi << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.2;
  for (auto _ : state) {
    const Sim3d S = Sim3d::Exp(xi);
    benchmark::DoNotOptimize(xi = S.Log());
  }
}
BENCHMARK(BM_Sim3_ExpLog);

}  // namespace
}  // namespace cairn::factors
