// The inertial-only MAP initialiser (frontend/inertial_initializer.h) on 10 and 20 keyframes
// (0.25 s apart) of excited synthetic motion at EuRoC IMU noise
// (tests/common/synthetic_inertial.h), monocular (scale estimated, visual world scaled by 0.4) and
// stereo (scale fixed); and the static initialiser on 1 s of samples at rest. Counters: success,
// iterations, scale error [%] and gravity error [deg] against the known answer.
#include <benchmark/benchmark.h>

#include <cmath>

#include "cairn/frontend/inertial_initializer.h"
#include "common/synthetic_inertial.h"

namespace cairn::frontend {
namespace {

test::InertialScenario Scenario(int num_keyframes, double scale) {
  test::InertialScenarioOptions options;
  options.duration = 0.25 * (num_keyframes - 1);
  options.scale = scale;
  options.noisy = true;
  options.bias.gyro = Eigen::Vector3d(0.002, -0.003, 0.001);
  options.bias.accel = Eigen::Vector3d(0.05, -0.03, 0.08);
  return test::MakeInertialScenario(options);
}

void BM_InitializeInertial(benchmark::State& state) {
  const int num_keyframes = static_cast<int>(state.range(0));
  const bool mono = state.range(1) != 0;
  const test::InertialScenario scenario = Scenario(num_keyframes, mono ? 0.4 : 1.0);
  InertialInitializerOptions options;
  options.estimate_scale = mono;
  InertialInitialization result;
  for (auto _ : state) {
    result = InitializeInertial(scenario.keyframes, options);
    benchmark::DoNotOptimize(result);
  }
  state.SetLabel(mono ? "mono" : "stereo");
  state.counters["success"] = result.success ? 1.0 : 0.0;
  state.counters["iterations"] = result.iterations;
  state.counters["scale_err_pct"] = 100.0 * std::abs(result.scale / scenario.scale - 1.0);
  state.counters["gravity_err_deg"] = test::AngleDeg(
      result.world_from_gravity * Eigen::Vector3d(0, 0, -1), scenario.GravityDirection());
}
BENCHMARK(BM_InitializeInertial)
    ->ArgsProduct({{10, 20}, {1, 0}})
    ->ArgNames({"keyframes", "mono"})
    ->Unit(benchmark::kMillisecond);

void BM_InitializeStatic(benchmark::State& state) {
  test::InertialScenarioOptions options;
  options.constant_velocity = true;
  const test::InertialScenario scenario = test::MakeInertialScenario(options);
  StaticInitializerOptions static_options;
  static_options.max_accel_std = 1e3;  // the samples' values do not change the cost
  static_options.max_gyro_std = 1e3;
  static_options.gravity_magnitude_tolerance = 1e3;
  StaticInitialization result;
  for (auto _ : state) {
    result = InitializeStatic(scenario.imu, static_options);
    benchmark::DoNotOptimize(result);
  }
  state.counters["samples"] = result.num_samples;
}
BENCHMARK(BM_InitializeStatic)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cairn::frontend
