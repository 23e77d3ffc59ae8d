// Camera projection: analytic ProjectWithJacobian (uv with d_uv_d_point and d_uv_d_params) vs the
// templated Project on ceres::Jet<double, 3 + kNumParams> (the same two Jacobians by autodiff),
// and Unproject of the projected pixels, on the EuRoC (pinhole, radtan), TUM RGB-D fr1 (radtan5)
// and TUM-VI (equidistant) calibrations and a wide-angle rational lens. Each iteration projects
// (unprojects) one point (pixel) from a fixed set of 1024 random in-domain points.
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include "cairn/factors/camera_models.h"

namespace cairn::factors {
namespace {

template <typename Model>
std::vector<double> BenchmarkParams() {
  if constexpr (Model::kType == CameraModelType::kPinhole) {
    return {458.654, 457.296, 367.215, 248.375};
  } else if constexpr (Model::kType == CameraModelType::kRadialTangential) {
    return {458.654,     457.296,    367.215,    248.375,
            -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  } else if constexpr (Model::kType == CameraModelType::kRadialTangentialK3) {
    return {517.3, 516.5, 318.6, 255.3, 0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
  } else if constexpr (Model::kType == CameraModelType::kRational) {
    return {450.0, 452.0, 639.5, 399.5, 0.1, 0.002, 0.0004, -0.0003, 1e-4, 0.6, 0.01, 5e-4};
  } else {
    return {190.978,      190.973,     254.932,       256.897,
            0.0034823894, 0.000715034, -0.0020532361, 0.000202936};
  }
}

template <typename Model>
std::vector<Eigen::Vector3d> BenchmarkPoints() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  std::uniform_real_distribution<double> depth(0.5, 5.0);
  std::vector<Eigen::Vector3d> points;
  while (points.size() < 1024) {
    const double z = depth(rng);
    const Eigen::Vector3d p(u(rng) * z, u(rng) * z, z);
    double uv[2];
    if (Model::ProjectWithJacobian(BenchmarkParams<Model>().data(), p.data(), uv, nullptr,
                                   nullptr)) {
      points.push_back(p);
    }
  }
  return points;
}

template <typename Model>
void BM_Analytic(benchmark::State& state) {
  const std::vector<double> params = BenchmarkParams<Model>();
  const std::vector<Eigen::Vector3d> points = BenchmarkPoints<Model>();
  double uv[2];
  double d_uv_d_point[6];
  double d_uv_d_params[2 * Model::kNumParams];
  size_t i = 0;
  for (auto _ : state) {
    const bool ok = Model::ProjectWithJacobian(params.data(), points[i].data(), uv, d_uv_d_point,
                                               d_uv_d_params);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(uv);
    benchmark::DoNotOptimize(d_uv_d_point);
    benchmark::DoNotOptimize(d_uv_d_params);
    i = (i + 1) & 1023;
  }
}

template <typename Model>
void BM_AutoDiff(benchmark::State& state) {
  using Jet = ceres::Jet<double, 3 + Model::kNumParams>;
  const std::vector<double> params = BenchmarkParams<Model>();
  const std::vector<Eigen::Vector3d> points = BenchmarkPoints<Model>();
  Jet params_jet[Model::kNumParams];
  for (int k = 0; k < Model::kNumParams; ++k) params_jet[k] = Jet(params[k], 3 + k);
  Jet uv[2];
  size_t i = 0;
  for (auto _ : state) {
    const Jet point[3] = {Jet(points[i].x(), 0), Jet(points[i].y(), 1), Jet(points[i].z(), 2)};
    const bool ok = Model::Project(params_jet, point, uv);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(uv);
    i = (i + 1) & 1023;
  }
}

template <typename Model>
void BM_Unproject(benchmark::State& state) {
  const std::vector<double> params = BenchmarkParams<Model>();
  std::vector<Eigen::Vector2d> pixels;
  for (const Eigen::Vector3d& p : BenchmarkPoints<Model>()) {
    pixels.emplace_back();
    Model::ProjectWithJacobian(params.data(), p.data(), pixels.back().data(), nullptr, nullptr);
  }
  double bearing[3];
  size_t i = 0;
  for (auto _ : state) {
    const bool ok = Model::Unproject(params.data(), pixels[i].data(), bearing);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(bearing);
    i = (i + 1) & 1023;
  }
}

void BM_CameraProject_Pinhole_Analytic(benchmark::State& state) {
  BM_Analytic<PinholeModel>(state);
}
void BM_CameraProject_Pinhole_AutoDiff(benchmark::State& state) {
  BM_AutoDiff<PinholeModel>(state);
}
void BM_CameraProject_RadialTangential_Analytic(benchmark::State& state) {
  BM_Analytic<RadialTangentialModel>(state);
}
void BM_CameraProject_RadialTangential_AutoDiff(benchmark::State& state) {
  BM_AutoDiff<RadialTangentialModel>(state);
}
void BM_CameraProject_Equidistant_Analytic(benchmark::State& state) {
  BM_Analytic<EquidistantModel>(state);
}
void BM_CameraProject_Equidistant_AutoDiff(benchmark::State& state) {
  BM_AutoDiff<EquidistantModel>(state);
}
void BM_CameraProject_RadialTangentialK3_Analytic(benchmark::State& state) {
  BM_Analytic<RadialTangentialK3Model>(state);
}
void BM_CameraProject_RadialTangentialK3_AutoDiff(benchmark::State& state) {
  BM_AutoDiff<RadialTangentialK3Model>(state);
}
void BM_CameraProject_Rational_Analytic(benchmark::State& state) {
  BM_Analytic<RationalModel>(state);
}
void BM_CameraProject_Rational_AutoDiff(benchmark::State& state) {
  BM_AutoDiff<RationalModel>(state);
}
void BM_CameraUnproject_RadialTangential(benchmark::State& state) {
  BM_Unproject<RadialTangentialModel>(state);
}
void BM_CameraUnproject_RadialTangentialK3(benchmark::State& state) {
  BM_Unproject<RadialTangentialK3Model>(state);
}
void BM_CameraUnproject_Rational(benchmark::State& state) { BM_Unproject<RationalModel>(state); }
void BM_CameraUnproject_Equidistant(benchmark::State& state) {
  BM_Unproject<EquidistantModel>(state);
}
BENCHMARK(BM_CameraProject_Pinhole_Analytic);
BENCHMARK(BM_CameraProject_Pinhole_AutoDiff);
BENCHMARK(BM_CameraProject_RadialTangential_Analytic);
BENCHMARK(BM_CameraProject_RadialTangential_AutoDiff);
BENCHMARK(BM_CameraProject_Equidistant_Analytic);
BENCHMARK(BM_CameraProject_Equidistant_AutoDiff);
BENCHMARK(BM_CameraProject_RadialTangentialK3_Analytic);
BENCHMARK(BM_CameraProject_RadialTangentialK3_AutoDiff);
BENCHMARK(BM_CameraProject_Rational_Analytic);
BENCHMARK(BM_CameraProject_Rational_AutoDiff);
BENCHMARK(BM_CameraUnproject_RadialTangential);
BENCHMARK(BM_CameraUnproject_RadialTangentialK3);
BENCHMARK(BM_CameraUnproject_Rational);
BENCHMARK(BM_CameraUnproject_Equidistant);

}  // namespace
}  // namespace cairn::factors
