// Loop correction (backend::CorrectLoop: propagation, fusion, essential graph, write-back) on a
// drifted circular map of N keyframes, each creating 30 landmarks observed by it and the next two
// keyframes, closed by one loop between the last keyframe and the first.
// Issue 12's goal: essential graph of 500 keyframes <= 300 ms.
#include <algorithm>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "cairn/backend/loop_correction.h"

namespace cairn::backend {
namespace {

using factors::SE3d;
using factors::Sim3d;
using factors::SO3d;

constexpr int kPointsPerKeyframe = 30;
constexpr double kPi = 3.14159265358979323846;

struct Scene {
  Map map;
  LoopConstraint loop;
};

Scene MakeScene(int n, bool monocular) {
  Scene scene;
  std::vector<SE3d> truth;
  std::vector<Sim3d> drifted;
  const Sim3d bias(SO3d::Exp(Eigen::Vector3d(0, 0, 0.002)), Eigen::Vector3d::Zero(),
                   monocular ? 1.002 : 1.0);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    truth.emplace_back(SO3d::Exp(Eigen::Vector3d(0, 0, a)),
                       Eigen::Vector3d(20 * std::cos(a), 20 * std::sin(a), 0));
    drifted.push_back(i == 0 ? Sim3d(truth[0])
                             : drifted[i - 1] * Sim3d(truth[i - 1].Inverse() * truth[i]) * bias);
    for (int k = 0; k < kPointsPerKeyframe; ++k) {
      Landmark l;
      l.id = static_cast<LandmarkId>(i) * kPointsPerKeyframe + k;
      const int column = k % 6, row = k / 6;  // a 6-wide grid
      l.point_in_world = drifted[i] * Eigen::Vector3d(0.1 * column - 0.3, 0.1 * row, 4.0);
      scene.map.AddLandmark(l);
    }
    Keyframe kf;
    kf.id = i;
    kf.SetWorldFromBody(SE3d(drifted[i].rotation(), drifted[i].translation()));
    for (int j = std::max(0, i - 2); j <= i; ++j) {
      for (int k = 0; k < kPointsPerKeyframe; ++k) {
        Observation o;
        o.keyframe_id = i;
        o.landmark_id = static_cast<LandmarkId>(j) * kPointsPerKeyframe + k;
        kf.observations.push_back(o);
      }
    }
    scene.map.AddKeyframe(kf);
  }
  scene.loop.query = n - 1;
  scene.loop.match = 0;
  scene.loop.match_S_query = Sim3d(truth[0].Inverse() * truth[n - 1]) *
                             Sim3d(SO3d(), Eigen::Vector3d::Zero(), 1.0 / drifted[n - 1].scale());
  return scene;
}

void BM_CorrectLoop(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool monocular = state.range(1) != 0;
  const Scene scene = MakeScene(n, monocular);
  LoopCorrectionOptions options;
  options.fix_scale = !monocular;
  double solve = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    Map map = scene.map;
    state.ResumeTiming();
    const LoopCorrectionSummary s = CorrectLoop(scene.loop, {}, {}, options, &map);
    benchmark::DoNotOptimize(s.pose_graph.final_cost);
    solve += s.pose_graph.solve_seconds;
  }
  state.counters["solve_ms"] = benchmark::Counter(1e3 * solve / state.iterations());
  state.SetLabel(monocular ? "Sim(3)" : "SE(3)");
}
BENCHMARK(BM_CorrectLoop)->ArgsProduct({{100, 500, 1000}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cairn::backend
