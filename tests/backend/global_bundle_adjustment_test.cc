#include "cairn/backend/global_bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "backend/synthetic_stream_map.h"
#include "common/synthetic_stereo_stream.h"

namespace cairn::backend {
namespace {

using factors::SE3d;
using factors::SO3d;
using ::testing::HasSubstr;

struct Errors {
  double position_rmse = 0.0;
  double rotation_rmse = 0.0;
  double point_median = 0.0;  // far points (20 m, ~3 px disparity) are poorly fixed: median
};

Errors ComputeErrors(const test::SyntheticStereoStream& stream, const Map& map) {
  Errors e;
  for (const auto& kf : stream.keyframes) {
    const SE3d T = map.keyframe(kf.id).WorldFromBody();
    e.position_rmse += (T.translation() - kf.world_from_body_true.translation()).squaredNorm();
    e.rotation_rmse +=
        (kf.world_from_body_true.rotation().Inverse() * T.rotation()).Log().squaredNorm();
  }
  e.position_rmse = std::sqrt(e.position_rmse / stream.keyframes.size());
  e.rotation_rmse = std::sqrt(e.rotation_rmse / stream.keyframes.size());
  std::vector<double> point_errors;
  for (LandmarkId l : map.LandmarkIds()) {
    point_errors.push_back((map.landmark(l).point_in_world - stream.points_in_world[l]).norm());
  }
  std::sort(point_errors.begin(), point_errors.end());
  e.point_median = point_errors[point_errors.size() / 2];
  return e;
}

// A map of the stream with perturbed poses (5 cm, ~1 degree) and points (10 cm); keyframe 0 at
// its true pose (the gauge).
Map NoisyMap(const test::SyntheticStereoStream& stream, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  auto v3 = [&](double s) { return Eigen::Vector3d(s * n(rng), s * n(rng), s * n(rng)); };
  Map map;
  for (const auto& kf : stream.keyframes) {
    SE3d T = kf.world_from_body_true;
    if (kf.id > 0) T = SE3d(T.rotation() * SO3d::Exp(v3(0.017)), T.translation() + v3(0.05));
    for (const test::StreamLandmark& s : kf.new_landmarks) {
      Landmark l;
      l.id = s.id;
      l.point_in_world = stream.points_in_world[s.id] + v3(0.1);
      map.AddLandmark(l);
    }
    map.AddKeyframe(test::ToBackendKeyframe(kf, T, stream.options.pixel_sigma));
  }
  return map;
}

// 40 keyframes, ~100 stereo observations each, sigma 0.7 px. The ML estimate's error is set by
// the noise. Points: inverse depth uniform in [1/20, 1/1.5] m^-1, median depth ~2.8 m, where a
// disparity error of 0.7 sqrt(2) px gives sigma_z = z^2 sigma_d / (f b) ~ 0.15 m per observation,
// ~4 cm over the ~15 observations of a track: the median point error must be < 6 cm. Poses are
// registered against ~100 landmarks (~1 mm, ~3e-4 rad each), accumulating over 12 m of path to a
// few mm: position RMSE < 1 cm, rotation RMSE < 2e-3 rad, from an initial 8 cm / 30 mrad / 15 cm.
TEST(GlobalBundleAdjustmentTest, NoisyStartReachesGroundTruthWithinTheNoise) {
  test::StereoStreamOptions so;
  so.num_keyframes = 40;
  so.target_observations = 100;
  so.seed = 21;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  std::mt19937 rng(4);
  Map map = NoisyMap(stream, rng);
  const Errors before = ComputeErrors(stream, map);
  GlobalBundleAdjustmentOptions options;
  const GlobalBundleAdjustmentSummary s = GlobalBundleAdjustment(stream.rig, &map, options);
  const Errors after = ComputeErrors(stream, map);
  SCOPED_TRACE(s.ceres_report);
  EXPECT_TRUE(s.converged);
  EXPECT_LT(s.final_cost, 0.05 * s.initial_cost);
  std::printf(
      "position RMSE %.4f -> %.4f m, rotation RMSE %.4f -> %.5f rad, median point error "
      "%.4f -> %.4f m\n",
      before.position_rmse, after.position_rmse, before.rotation_rmse, after.rotation_rmse,
      before.point_median, after.point_median);
  EXPECT_EQ(s.num_keyframes, so.num_keyframes - 1);
  EXPECT_GT(before.position_rmse, 0.05);
  EXPECT_LT(after.position_rmse, 0.01);
  EXPECT_LT(after.rotation_rmse, 2e-3);
  EXPECT_LT(after.point_median, 0.06);
  EXPECT_LT(after.point_median, 0.5 * before.point_median);
  // The first keyframe is the gauge: untouched.
  EXPECT_TRUE(map.keyframe(0).WorldFromBody().translation().isApprox(
      stream.keyframes[0].world_from_body_true.translation(), 1e-12));
  // Whitened cost ~ half the residual count (chi-square): sigma is consistent with the noise.
  const double dof = 4.0 * map.num_observations();
  EXPECT_NEAR(2.0 * s.final_cost / dof, 1.0, 0.25);
  EXPECT_NO_THROW(map.Check());
}

// The map a loop correction leaves: keyframe k carries a drift D_k (a yaw of 0.2 deg and 1 cm per
// keyframe, accumulated), its new points with it. Global BA removes it: position RMSE < 1 cm.
// A should_stop() that says stop leaves the Map as it was (summary.interrupted).
TEST(GlobalBundleAdjustmentTest, RemovesAnInjectedDriftAndCanBeInterrupted) {
  test::StereoStreamOptions so;
  so.num_keyframes = 40;
  so.target_observations = 100;
  so.seed = 5;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  Map map;
  SE3d drift;
  const SE3d step(SO3d::Exp(Eigen::Vector3d(0, 0, 0.0035)), Eigen::Vector3d(0.01, 0, 0));
  for (const auto& kf : stream.keyframes) {
    if (kf.id > 0) drift = drift * step;
    for (const test::StreamLandmark& sl : kf.new_landmarks) {
      Landmark l;
      l.id = sl.id;
      l.point_in_world = drift * stream.points_in_world[sl.id];
      map.AddLandmark(l);
    }
    map.AddKeyframe(
        test::ToBackendKeyframe(kf, drift * kf.world_from_body_true, stream.options.pixel_sigma));
  }
  const Errors before = ComputeErrors(stream, map);
  ASSERT_GT(before.position_rmse, 0.1);

  GlobalBundleAdjustmentOptions stop;
  stop.should_stop = [] { return true; };
  const Map copy = map;
  const GlobalBundleAdjustmentSummary interrupted = GlobalBundleAdjustment(stream.rig, &map, stop);
  EXPECT_TRUE(interrupted.interrupted);
  for (KeyframeId id : map.KeyframeIds()) {
    EXPECT_EQ(map.keyframe(id).world_from_body, copy.keyframe(id).world_from_body);
  }

  const GlobalBundleAdjustmentSummary s =
      GlobalBundleAdjustment(stream.rig, &map, GlobalBundleAdjustmentOptions());
  EXPECT_FALSE(s.interrupted);
  const Errors after = ComputeErrors(stream, map);
  EXPECT_LT(after.position_rmse, 0.01) << "from " << before.position_rmse << " m";
  EXPECT_LT(after.rotation_rmse, 2e-3);
}

TEST(GlobalBundleAdjustmentTest, FixedKeyframesAndOutlierRejection) {
  test::StereoStreamOptions so;
  so.num_keyframes = 15;
  so.target_observations = 60;
  so.outlier_fraction = 0.05;
  so.seed = 22;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  std::mt19937 rng(5);
  Map map = NoisyMap(stream, rng);
  const SE3d kf3 = map.keyframe(3).WorldFromBody();
  GlobalBundleAdjustmentOptions options;
  options.fixed_keyframe_ids = {0, 3};
  options.reject_outliers = true;
  const GlobalBundleAdjustmentSummary s = GlobalBundleAdjustment(stream.rig, &map, options);
  EXPECT_EQ(s.num_keyframes, so.num_keyframes - 2);
  EXPECT_TRUE(map.keyframe(3).WorldFromBody().translation().isApprox(kf3.translation(), 1e-12));
  int injected = 0, survived = 0;
  for (const auto& kf : stream.keyframes) {
    for (const auto& o : kf.observations) {
      if (!o.is_outlier) continue;
      ++injected;
      survived += map.HasLandmark(o.landmark_id) &&
                  map.keyframe(kf.id).FindObservation(0, o.landmark_id) != nullptr;
    }
  }
  ASSERT_GT(injected, 10);
  EXPECT_GE(s.outliers_removed, injected - survived);
  EXPECT_LE(survived, injected / 10);
  EXPECT_NO_THROW(map.Check());
}

TEST(GlobalBundleAdjustmentTest, BadOptionsAreNamed) {
  EXPECT_NO_THROW(GlobalBundleAdjustmentOptions().Check());
  auto expect_bad = [](auto mutate, const std::string& field) {
    GlobalBundleAdjustmentOptions o;
    mutate(o);
    try {
      o.Check();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("GlobalBundleAdjustmentOptions." + field));
    }
  };
  expect_bad([](auto& o) { o.solver.linear_solver = ceres::DENSE_QR; }, "solver.linear_solver");
  expect_bad([](auto& o) { o.solver.loss_scale = -1.0; }, "solver.loss_scale");
  expect_bad([](auto& o) { o.solver.max_iterations = 0; }, "solver.max_iterations");
  expect_bad([](auto& o) { o.solver.num_threads = 0; }, "solver.num_threads");
  expect_bad([](auto& o) { o.chi2_stereo = 0.0; }, "chi2_stereo");
  test::StereoStreamOptions so;
  so.num_keyframes = 3;
  so.target_observations = 20;
  const test::SyntheticStereoStream stream = test::SyntheticStereoStream::Generate(so);
  std::mt19937 rng(1);
  Map map = NoisyMap(stream, rng);
  GlobalBundleAdjustmentOptions options;
  options.fixed_keyframe_ids = {7};
  try {
    GlobalBundleAdjustment(stream.rig, &map, options);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown keyframe id 7"));
  }
  EXPECT_THROW(GlobalBundleAdjustment(stream.rig, nullptr, {}), std::invalid_argument);
  factors::CameraRig mono;
  mono.AddCamera("left", stream.rig.camera(0), stream.rig.body_from_cam(0));
  EXPECT_THROW(GlobalBundleAdjustment(mono, &map, {}), std::invalid_argument);  // no camera 1
}

}  // namespace
}  // namespace cairn::backend
