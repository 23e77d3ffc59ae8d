// Rendering throughput of the sim/ renderer: EuRoC-like 752 x 480 radial-tangential stereo pairs of
// the default world along a loop through the room (items_per_second = stereo pairs per second).
// Arguments: samples per pixel (1, 4), adaptive (1) or full (0) supersampling.
#include <sys/resource.h>

#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include "cairn/factors/camera_rig.h"
#include "cairn/sim/default_rig.h"
#include "cairn/sim/renderer.h"
#include "cairn/sim/world.h"

namespace cairn::sim {
namespace {

// CPU seconds of the whole process (every thread).
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// Besides items_per_second (wall clock, which counts other processes' load), reports the CPU time
// of all threads per pair and the throughput it implies on two otherwise idle cores.
void ReportCpu(benchmark::State& state, double cpu_seconds) {
  const double per_pair = cpu_seconds / static_cast<double>(state.iterations());
  state.counters["cpu_ms_per_pair"] = 1e3 * per_pair;
  state.counters["pairs_per_s_on_2_idle_cores"] = 2.0 / per_pair;
}

// Body poses on a loop through the room; body x up, body z (the cameras' optical axes) horizontal.
std::vector<factors::SE3d> LoopPoses(int count) {
  std::vector<factors::SE3d> poses;
  for (int i = 0; i < count; ++i) {
    const double a = 2.0 * M_PI * i / count;
    const Eigen::Vector3d position(-0.5 + 1.8 * std::cos(a), 0.5 + 1.5 * std::sin(a),
                                   1.4 + 0.3 * std::sin(3 * a));
    const double yaw = a + 0.6 * std::sin(2 * a);
    const Eigen::Vector3d forward(std::cos(yaw), std::sin(yaw), -0.15);
    const Eigen::Vector3d bz = forward.normalized();
    const Eigen::Vector3d bx =
        (Eigen::Vector3d::UnitZ() - bz.dot(Eigen::Vector3d::UnitZ()) * bz).normalized();
    Eigen::Matrix3d R;
    R.col(0) = bx;
    R.col(1) = bz.cross(bx);
    R.col(2) = bz;
    poses.emplace_back(Eigen::Quaterniond(R), position);
  }
  return poses;
}

void BM_RenderStereoPair(benchmark::State& state) {
  RenderOptions options;
  options.samples_per_pixel = static_cast<int>(state.range(0));
  options.adaptive = state.range(1) != 0;
  const Renderer renderer(DefaultWorld(), options);
  const factors::CameraRig rig = EurocStereoRig();
  const std::vector<factors::SE3d> poses = LoopPoses(64);
  // Builds the per-camera ray tables outside the timed loop.
  for (int c = 0; c < 2; ++c) renderer.Render(rig.camera(c), poses[0] * rig.body_from_cam(c), 0.0);
  std::size_t k = 0;
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    const factors::SE3d& world_from_body = poses[k % poses.size()];
    for (int c = 0; c < 2; ++c) {
      RenderedFrame frame =
          renderer.Render(rig.camera(c), world_from_body * rig.body_from_cam(c), 0.05 * k);
      benchmark::DoNotOptimize(frame.image.data);
    }
    ++k;
  }
  ReportCpu(state, ProcessCpuSeconds() - cpu_start);
  state.SetItemsProcessed(state.iterations());
  state.SetLabel("pairs/s = items_per_second");
}
BENCHMARK(BM_RenderStereoPair)
    ->ArgNames({"spp", "adaptive"})
    ->Args({4, 1})
    ->Args({4, 0})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_RenderStereoPairDepthMotionBlur(benchmark::State& state) {
  RenderOptions options;
  options.depth = true;
  options.motion_blur = true;
  options.motion_blur_subframes = static_cast<int>(state.range(0));
  World world = DefaultWorld();
  AddRandomMovingObjects(4, 1, &world);
  const Renderer renderer(world, options);
  const factors::CameraRig rig = EurocStereoRig();
  const std::vector<factors::SE3d> poses = LoopPoses(64);
  for (int c = 0; c < 2; ++c) renderer.Render(rig.camera(c), poses[0] * rig.body_from_cam(c), 0.0);
  std::size_t k = 0;
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    const factors::SE3d& world_from_body = poses[k % poses.size()];
    for (int c = 0; c < 2; ++c) {
      RenderedFrame frame =
          renderer.Render(rig.camera(c), world_from_body * rig.body_from_cam(c), 0.05 * k);
      benchmark::DoNotOptimize(frame.image.data);
    }
    ++k;
  }
  ReportCpu(state, ProcessCpuSeconds() - cpu_start);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderStereoPairDepthMotionBlur)
    ->ArgName("subframes")
    ->Arg(4)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_BuildDefaultWorldTextures(benchmark::State& state) {
  const World world = DefaultWorld();
  for (auto _ : state) {
    Renderer renderer(world, RenderOptions());
    benchmark::DoNotOptimize(&renderer);
  }
}
BENCHMARK(BM_BuildDefaultWorldTextures)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BuildCameraTables(benchmark::State& state) {
  const factors::CameraRig rig = EurocStereoRig();
  const std::vector<factors::SE3d> poses = LoopPoses(4);
  for (auto _ : state) {
    // A fresh renderer of an empty world per iteration: the first render builds the tables.
    state.PauseTiming();
    Renderer fresh{World(), RenderOptions()};
    state.ResumeTiming();
    fresh.Render(rig.camera(0), poses[0] * rig.body_from_cam(0), 0.0);
  }
}
BENCHMARK(BM_BuildCameraTables)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace cairn::sim

BENCHMARK_MAIN();
