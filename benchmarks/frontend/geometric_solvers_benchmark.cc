// Geometric verification (frontend/geometric_solvers.h) on synthetic data with a known answer:
//  - one relocalisation attempt: P3P RANSAC + refinement on 300 2D-3D correspondences with 50 %
//    outliers and 1 px noise (issue 12's goal: <= 30 ms), and the same with Gao's P3P and with
//    GP3P on a 3-camera rig;
//  - one loop verification: Sim(3) RANSAC + two-way refinement on 200 keyframe matches with 40 %
//    outliers, 1 px and 0.5 % depth noise (goal: <= 50 ms), and its SE(3) variant (fixed scale,
//    RefineRigid) and the 3D-3D SE(3) alignment.
// Counters: inliers found (and, for the loop, whether all are true inliers).
#include <benchmark/benchmark.h>

#include "cairn/frontend/geometric_solvers.h"
#include "common/synthetic_geometry.h"

namespace cairn::frontend {
namespace {

test::SyntheticAbsoluteProblem RelocalisationScene(int num_cameras) {
  test::SyntheticAbsoluteOptions options;
  options.num_points = 300;
  options.num_cameras = num_cameras;
  options.pixel_sigma = 1.0;
  options.outlier_ratio = 0.5;
  return test::MakeSyntheticAbsoluteProblem(options, 11);
}

AbsolutePoseOptions RelocalisationOptions(P3PSolver solver) {
  AbsolutePoseOptions options;
  options.solver = solver;
  options.max_angle_error = AngleFromPixels(4.0, 500.0);
  return options;
}

void BM_RelocalisationP3P(benchmark::State& state) {
  const test::SyntheticAbsoluteProblem p = RelocalisationScene(1);
  const AbsolutePoseOptions options =
      RelocalisationOptions(state.range(0) == 0 ? P3PSolver::kKneip : P3PSolver::kGao);
  PoseEstimate e;
  for (auto _ : state) {
    e = EstimateAbsolutePose(p.bearings_in_cam, p.points_in_world, options);
    benchmark::DoNotOptimize(e);
  }
  state.SetLabel(state.range(0) == 0 ? "kneip" : "gao");
  state.counters["inliers"] = static_cast<double>(e.inliers.size());
  state.counters["hypotheses"] = e.iterations;
}
BENCHMARK(BM_RelocalisationP3P)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_RelocalisationGP3PRig(benchmark::State& state) {
  const test::SyntheticAbsoluteProblem p = RelocalisationScene(3);
  const AbsolutePoseOptions options = RelocalisationOptions(P3PSolver::kKneip);
  PoseEstimate e;
  for (auto _ : state) {
    e = EstimateRigAbsolutePose(p.bearings_in_cam, p.camera_indices, p.points_in_world,
                                p.body_from_cam, options);
    benchmark::DoNotOptimize(e);
  }
  state.counters["inliers"] = static_cast<double>(e.inliers.size());
  state.counters["hypotheses"] = e.iterations;
}
BENCHMARK(BM_RelocalisationGP3PRig)->Unit(benchmark::kMillisecond);

test::SyntheticKeyframePair LoopScene(double scale) {
  test::SyntheticKeyframePairOptions options;
  options.num_matches = 200;
  options.scale = scale;
  options.pixel_sigma = 1.0;
  options.point_sigma_ratio = 0.005;
  options.outlier_ratio = 0.4;
  return test::MakeSyntheticKeyframePair(options, 12);
}

template <typename Estimate>
void ReportLoop(benchmark::State& state, const Estimate& e, const std::vector<bool>& is_outlier) {
  int false_inliers = 0;
  for (int i : e.inliers) false_inliers += is_outlier[i] ? 1 : 0;
  state.counters["inliers"] = static_cast<double>(e.inliers.size());
  state.counters["false_inliers"] = false_inliers;
}

void BM_LoopVerificationSim3(benchmark::State& state) {
  const test::SyntheticKeyframePair p = LoopScene(1.8);
  const factors::Camera camera = test::SyntheticPinhole();
  SimilarityEstimate refined;
  for (auto _ : state) {
    const SimilarityEstimate start = EstimateSimilarity(p.matches, camera, camera, {});
    refined = RefineSimilarity(p.matches, camera, camera, start.transform, {});
    benchmark::DoNotOptimize(refined);
  }
  ReportLoop(state, refined, p.is_outlier);
}
BENCHMARK(BM_LoopVerificationSim3)->Unit(benchmark::kMillisecond);

void BM_LoopVerificationSE3(benchmark::State& state) {
  const test::SyntheticKeyframePair p = LoopScene(1.0);
  const factors::Camera camera = test::SyntheticPinhole();
  SimilarityRansacOptions ransac;
  ransac.fix_scale = true;
  PoseEstimate refined;
  for (auto _ : state) {
    const SimilarityEstimate start = EstimateSimilarity(p.matches, camera, camera, ransac);
    refined = RefineRigid(p.matches, camera, camera, start.transform.Rigid(), {});
    benchmark::DoNotOptimize(refined);
  }
  ReportLoop(state, refined, p.is_outlier);
}
BENCHMARK(BM_LoopVerificationSE3)->Unit(benchmark::kMillisecond);

void BM_RigidAlignment3D3D(benchmark::State& state) {
  const test::SyntheticKeyframePair p = LoopScene(1.0);
  std::vector<Eigen::Vector3d> in_cam1, in_cam2;
  for (const KeyframeMatch& m : p.matches) {
    in_cam1.push_back(m.point_in_cam1);
    in_cam2.push_back(m.point_in_cam2);
  }
  RigidAlignmentOptions options;
  options.max_point_error = 0.1;
  PoseEstimate e;
  for (auto _ : state) {
    e = EstimateRigidAlignment(in_cam1, in_cam2, options);
    benchmark::DoNotOptimize(e);
  }
  ReportLoop(state, e, p.is_outlier);
}
BENCHMARK(BM_RigidAlignment3D3D)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cairn::frontend
