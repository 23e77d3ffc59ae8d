// Analytic vs autodiff visual residuals (reprojection_factors.h): one Evaluate with residuals and
// every Jacobian, for the pinhole and radial-tangential models (EuRoC cam0 intrinsics).
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "cairn/factors/reprojection_factors.h"

namespace cairn::factors {
namespace {

template <typename Model>
ModelIntrinsics<Model> EurocIntrinsics();
template <>
ModelIntrinsics<PinholeModel> EurocIntrinsics<PinholeModel>() {
  ModelIntrinsics<PinholeModel> k;
  k << 458.654, 457.296, 367.215, 248.375;
  return k;
}
template <>
ModelIntrinsics<RadialTangentialModel> EurocIntrinsics<RadialTangentialModel>() {
  ModelIntrinsics<RadialTangentialModel> k;
  k << 458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05;
  return k;
}

SE3d Pose(double rx, double ry, double rz, double tx, double ty, double tz) {
  return SE3d(SO3d::Exp(Eigen::Vector3d(rx, ry, rz)), Eigen::Vector3d(tx, ty, tz));
}

// A body pose, a camera mounted on it and a landmark 3 m ahead of the camera.
struct Scene {
  SE3d world_from_body = Pose(0.3, -0.2, 0.5, 1.0, 2.0, -0.5);
  SE3d body_from_cam = Pose(-1.2, 0.05, -1.5, 0.02, -0.06, 0.01);  // EuRoC-like extrinsics
  SE3d body_from_right = body_from_cam * Pose(0.01, -0.02, 0.005, 0.11, 0.0, 0.0);
  Eigen::Vector3d point_in_cam = Eigen::Vector3d(0.4, -0.3, 3.0);
  Eigen::Vector3d point_in_world = world_from_body * (body_from_cam * point_in_cam);
  Eigen::Vector2d uv{300.0, 200.0};
  Eigen::Vector2d uv_right{280.0, 201.0};
  std::vector<double> pose = Data(world_from_body);
  // Inverse depth: the host keyframe 0.3 m behind the target, the landmark on a unit bearing.
  SE3d world_from_host = world_from_body * Pose(0.02, -0.05, 0.01, -0.1, 0.05, -0.3);
  std::vector<double> host_pose = Data(world_from_host);
  Eigen::Vector3d point_in_host_cam = (world_from_host * body_from_cam).Inverse() * point_in_world;
  Eigen::Vector3d bearing = point_in_host_cam.normalized();
  double inverse_depth = 1.0 / point_in_host_cam.norm();

  static std::vector<double> Data(const SE3d& T) {
    std::vector<double> v(7);
    T.ToData(v.data());
    return v;
  }
};

template <int kResiduals, int... kSizes>
void RunEvaluate(benchmark::State& state, const ceres::CostFunction& cost,
                 std::vector<const double*> params) {
  std::vector<std::vector<double>> storage = {std::vector<double>(kResiduals * kSizes)...};
  std::vector<double*> jacobians;
  jacobians.reserve(storage.size());
  for (auto& s : storage) jacobians.push_back(s.data());
  double residuals[kResiduals];
  for (auto _ : state) {
    const bool ok = cost.Evaluate(params.data(), residuals, jacobians.data());
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(residuals);
    benchmark::DoNotOptimize(jacobians.data());
    benchmark::ClobberMemory();
  }
  if (!cost.Evaluate(params.data(), residuals, jacobians.data())) state.SkipWithError("failed");
}

template <typename Model, bool kAnalytic>
void BM_Mono(benchmark::State& state) {
  const Scene s;
  const auto k = EurocIntrinsics<Model>();
  const std::unique_ptr<ceres::CostFunction> cost =
      kAnalytic ? std::make_unique<MonoReprojectionCostFunction<Model>>(k, s.body_from_cam, s.uv)
                : MonoReprojectionError<Model>::Create(k, s.body_from_cam, s.uv);
  RunEvaluate<2, 7, 3>(state, *cost, {s.pose.data(), s.point_in_world.data()});
}

template <typename Model, bool kAnalytic>
void BM_InverseDepth(benchmark::State& state) {
  const Scene s;
  const auto k = EurocIntrinsics<Model>();
  const std::unique_ptr<ceres::CostFunction> cost =
      kAnalytic ? std::make_unique<InverseDepthReprojectionCostFunction<Model>>(
                      k, s.body_from_cam, s.body_from_cam, s.bearing, s.uv)
                : InverseDepthReprojectionError<Model>::Create(k, s.body_from_cam, s.body_from_cam,
                                                               s.bearing, s.uv);
  RunEvaluate<2, 7, 7, 1>(state, *cost, {s.host_pose.data(), s.pose.data(), &s.inverse_depth});
}

template <typename Model, bool kAnalytic>
void BM_Stereo(benchmark::State& state) {
  const Scene s;
  const auto k = EurocIntrinsics<Model>();
  const std::unique_ptr<ceres::CostFunction> cost =
      kAnalytic ? std::make_unique<StereoReprojectionCostFunction<Model>>(
                      k, s.body_from_cam, k, s.body_from_right, s.uv, s.uv_right)
                : StereoReprojectionError<Model>::Create(k, s.body_from_cam, k, s.body_from_right,
                                                         s.uv, s.uv_right);
  RunEvaluate<4, 7, 3>(state, *cost, {s.pose.data(), s.point_in_world.data()});
}

template <typename Model, bool kAnalytic>
void BM_Depth(benchmark::State& state) {
  const Scene s;
  const auto k = EurocIntrinsics<Model>();
  const double depth = s.point_in_cam.z() + 0.01;
  const std::unique_ptr<ceres::CostFunction> cost =
      kAnalytic
          ? std::make_unique<DepthReprojectionCostFunction<Model>>(k, s.body_from_cam, s.uv, depth)
          : DepthReprojectionError<Model>::Create(k, s.body_from_cam, s.uv, depth);
  RunEvaluate<3, 7, 3>(state, *cost, {s.pose.data(), s.point_in_world.data()});
}

template <typename Model>
void BM_MonoReprojection_Analytic(benchmark::State& state) {
  BM_Mono<Model, true>(state);
}
template <typename Model>
void BM_MonoReprojection_AutoDiff(benchmark::State& state) {
  BM_Mono<Model, false>(state);
}
template <typename Model>
void BM_InverseDepthReprojection_Analytic(benchmark::State& state) {
  BM_InverseDepth<Model, true>(state);
}
template <typename Model>
void BM_InverseDepthReprojection_AutoDiff(benchmark::State& state) {
  BM_InverseDepth<Model, false>(state);
}
template <typename Model>
void BM_StereoReprojection_Analytic(benchmark::State& state) {
  BM_Stereo<Model, true>(state);
}
template <typename Model>
void BM_StereoReprojection_AutoDiff(benchmark::State& state) {
  BM_Stereo<Model, false>(state);
}
template <typename Model>
void BM_DepthReprojection_Analytic(benchmark::State& state) {
  BM_Depth<Model, true>(state);
}
template <typename Model>
void BM_DepthReprojection_AutoDiff(benchmark::State& state) {
  BM_Depth<Model, false>(state);
}

BENCHMARK_TEMPLATE(BM_MonoReprojection_Analytic, PinholeModel);
BENCHMARK_TEMPLATE(BM_MonoReprojection_AutoDiff, PinholeModel);
BENCHMARK_TEMPLATE(BM_MonoReprojection_Analytic, RadialTangentialModel);
BENCHMARK_TEMPLATE(BM_MonoReprojection_AutoDiff, RadialTangentialModel);
BENCHMARK_TEMPLATE(BM_InverseDepthReprojection_Analytic, PinholeModel);
BENCHMARK_TEMPLATE(BM_InverseDepthReprojection_AutoDiff, PinholeModel);
BENCHMARK_TEMPLATE(BM_InverseDepthReprojection_Analytic, RadialTangentialModel);
BENCHMARK_TEMPLATE(BM_InverseDepthReprojection_AutoDiff, RadialTangentialModel);
BENCHMARK_TEMPLATE(BM_StereoReprojection_Analytic, PinholeModel);
BENCHMARK_TEMPLATE(BM_StereoReprojection_AutoDiff, PinholeModel);
BENCHMARK_TEMPLATE(BM_StereoReprojection_Analytic, RadialTangentialModel);
BENCHMARK_TEMPLATE(BM_StereoReprojection_AutoDiff, RadialTangentialModel);
BENCHMARK_TEMPLATE(BM_DepthReprojection_Analytic, PinholeModel);
BENCHMARK_TEMPLATE(BM_DepthReprojection_AutoDiff, PinholeModel);
BENCHMARK_TEMPLATE(BM_DepthReprojection_Analytic, RadialTangentialModel);
BENCHMARK_TEMPLATE(BM_DepthReprojection_AutoDiff, RadialTangentialModel);

}  // namespace
}  // namespace cairn::factors
