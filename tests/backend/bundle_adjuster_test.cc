#include "cairn/backend/bundle_adjuster.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/rotation.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "common/synthetic_scene.h"

namespace cairn::backend {
namespace {

constexpr uint32_t kSceneSeed = 11;
constexpr uint32_t kNoiseSeed = 12;
constexpr double kPixelSigma = 0.5;

// The synthetic scene (camera looking down +z, y down, principal point (cx, cy)) as a BAL
// problem (camera looking down -z, y up, centred pixels): R_bal = Rx(pi) R_cw, t_bal = Rx(pi)
// t_cw, so P_bal = (x, -y, -z), p_bal = -P_bal.xy / P_bal.z = (x / z, -y / z) and the pixel
// becomes (u - cx, -(v - cy)). f, k1, k2 carry over.
BalProblem ToBal(const test::SyntheticScene& scene) {
  BalProblem p;
  const Eigen::Matrix3d flip = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  for (const test::SyntheticCamera& cam : scene.cameras) {
    const Eigen::Matrix3d R = flip * cam.cam_from_world.rotation().Matrix();
    const Eigen::Vector3d t = flip * cam.cam_from_world.translation();
    double w[3];
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(R.data()), w);
    for (const double v : {w[0], w[1], w[2], t[0], t[1], t[2], cam.focal, cam.k1, cam.k2}) {
      p.cameras.push_back(v);
    }
  }
  for (const Eigen::Vector3d& X : scene.points) {
    p.points.insert(p.points.end(), {X[0], X[1], X[2]});
  }
  for (const test::SyntheticObservation& o : scene.observations) {
    const test::SyntheticCamera& cam = scene.cameras[o.camera];
    p.observations.push_back(
        {o.camera, o.point, Eigen::Vector2d(o.uv.x() - cam.cx, -(o.uv.y() - cam.cy))});
  }
  return p;
}

Eigen::Vector3d CameraCenter(const BalProblem& p, int i) {
  const double* cam = p.camera(i);
  const double minus_w[3] = {-cam[0], -cam[1], -cam[2]};
  double c[3];
  ceres::AngleAxisRotatePoint(minus_w, cam + 3, c);
  return -Eigen::Vector3d(c[0], c[1], c[2]);
}

// Points and camera centres of `p` as columns.
Eigen::Matrix3Xd Structure(const BalProblem& p) {
  Eigen::Matrix3Xd m(3, p.num_points() + p.num_cameras());
  for (int j = 0; j < p.num_points(); ++j) m.col(j) = Eigen::Vector3d::Map(p.point(j));
  for (int i = 0; i < p.num_cameras(); ++i) m.col(p.num_points() + i) = CameraCenter(p, i);
  return m;
}

// RMS point error of `estimate` against `truth` after the best similarity alignment (Umeyama on
// points and camera centres): BA fixes the scene only up to a similarity (7-dof gauge).
double AlignedPointRms(const BalProblem& estimate, const BalProblem& truth) {
  const Eigen::Matrix3Xd a = Structure(estimate), b = Structure(truth);
  const Eigen::Matrix4d S = Eigen::umeyama(a, b, true);
  const Eigen::Matrix3Xd aligned =
      (S.topLeftCorner<3, 3>() * a).colwise() + S.topRightCorner<3, 1>();
  const int n = truth.num_points();
  return std::sqrt((aligned.leftCols(n) - b.leftCols(n)).colwise().squaredNorm().mean());
}

struct NoisyScene {
  BalProblem truth;       // ground-truth parameters with the noisy observations
  BalProblem start;       // perturbed parameters with the noisy observations
  double mean_depth = 0;  // metres
};

NoisyScene MakeScene(double outlier_ratio = 0.0, int num_points = 400) {
  test::SyntheticSceneOptions scene_options;
  scene_options.num_cameras = 12;
  scene_options.num_points = num_points;
  scene_options.k1 = -0.05;
  scene_options.k2 = 0.01;
  const test::SyntheticScene clean = test::GenerateSyntheticScene(scene_options, kSceneSeed);
  test::SyntheticScene noisy_obs = clean;
  test::SyntheticNoiseOptions pixel_noise;
  pixel_noise.pixel_sigma = kPixelSigma;
  pixel_noise.outlier_ratio = outlier_ratio;
  test::AddSyntheticNoise(pixel_noise, kNoiseSeed, &noisy_obs);
  test::SyntheticScene perturbed = noisy_obs;
  test::SyntheticNoiseOptions pose_noise;
  pose_noise.rotation_sigma = 0.01;
  pose_noise.translation_sigma = 0.05;
  pose_noise.point_sigma = 0.05;
  test::AddSyntheticNoise(pose_noise, kNoiseSeed + 1, &perturbed);
  // AddSyntheticNoise with pixel_sigma 0 leaves the observations as they were.
  NoisyScene s;
  s.truth = ToBal(noisy_obs);
  s.start = ToBal(perturbed);
  double depth = 0.0;
  for (const test::SyntheticObservation& o : clean.observations) {
    depth += (clean.cameras[o.camera].cam_from_world * clean.points[o.point]).z();
  }
  s.mean_depth = depth / clean.observations.size();
  return s;
}

TEST(BundleAdjuster, SyntheticConversionMatchesTheSnavelyModel) {
  test::SyntheticSceneOptions options;
  options.k1 = -0.05;
  options.k2 = 0.01;
  const test::SyntheticScene scene = test::GenerateSyntheticScene(options, kSceneSeed);
  ASSERT_GT(scene.observations.size(), 500u);
  // Noise-free observations are exact projections: the BAL cost is zero to rounding.
  EXPECT_LT(BalCost(ToBal(scene)), 1e-16 * scene.observations.size());
  // Visibility: every observation is in its image, every point is seen at least twice.
  std::vector<int> track(scene.points.size(), 0);
  for (const test::SyntheticObservation& o : scene.observations) {
    EXPECT_TRUE(scene.cameras[o.camera].InImage(o.uv));
    ++track[o.point];
  }
  for (const int t : track) EXPECT_GE(t, options.min_track_length);
  // The noise injector: pixel noise of the requested sigma, outliers at the requested ratio.
  test::SyntheticScene noisy = scene;
  test::SyntheticNoiseOptions noise;
  noise.pixel_sigma = 2.0;
  noise.outlier_ratio = 0.1;
  const std::vector<int> outliers = test::AddSyntheticNoise(noise, kNoiseSeed, &noisy);
  const double n = static_cast<double>(scene.observations.size());
  EXPECT_NEAR(outliers.size() / n, 0.1, 4.0 * std::sqrt(0.1 * 0.9 / n));
  double sum_sq = 0.0;
  int inliers = 0;
  for (size_t k = 0, o = 0; k < scene.observations.size(); ++k) {
    if (o < outliers.size() && outliers[o] == static_cast<int>(k)) {
      ++o;
      continue;
    }
    sum_sq += (noisy.observations[k].uv - scene.observations[k].uv).squaredNorm();
    ++inliers;
  }
  EXPECT_NEAR(std::sqrt(sum_sq / (2.0 * inliers)), 2.0, 0.1);
}

TEST(BundleAdjuster, ReachesTheGroundTruthWithinTheNoise) {
  SCOPED_TRACE("scene seed " + std::to_string(kSceneSeed) + ", noise seed " +
               std::to_string(kNoiseSeed));
  NoisyScene s = MakeScene();
  const double truth_cost = BalCost(s.truth);
  const double start_rms = AlignedPointRms(s.start, s.truth);
  BundleAdjusterOptions options;
  options.max_iterations = 100;
  options.function_tolerance = 1e-10;
  const BundleAdjusterSummary summary = SolveBal(&s.start, options);
  EXPECT_TRUE(summary.converged) << summary.ceres_report;
  EXPECT_EQ(summary.engine, "native");  // the default for DENSE_SCHUR and the trivial loss
  EXPECT_GT(summary.iterations, 0);
  EXPECT_NEAR(summary.final_cost, BalCost(s.start), 1e-9 * summary.final_cost);

  // 1. The cost: at the optimum 2 cost / sigma^2 is chi-square with 2N - (p - 7) degrees of
  // freedom (p parameters, 7 of them gauge); its relative standard deviation sqrt(2 / dof) is
  // ~2 % here, so +-10 % is a 5-sigma band. The optimum is also no worse than the truth.
  const int n = s.start.num_observations();
  const int params = kBalCameraSize * s.start.num_cameras() + kBalPointSize * s.start.num_points();
  const double dof = 2.0 * n - (params - 7);
  ASSERT_GT(dof, 1000.0);
  const double normalized = 2.0 * summary.final_cost / (kPixelSigma * kPixelSigma) / dof;
  EXPECT_GT(normalized, 0.9);
  EXPECT_LT(normalized, 1.1);
  EXPECT_LE(summary.final_cost, truth_cost * (1.0 + 1e-9));

  // 2. The structure, after a similarity alignment (the gauge): a point seen in k views at depth
  // z is located to about sigma z / (f sqrt(k)) per axis; with k >= 2 that is at most
  // sigma z / f * sqrt(3 / 2) RMS over the 3 axes. Allow 2x that (intrinsics are estimated
  // too), and require a 5x improvement on the perturbed start.
  const double expected = kPixelSigma * s.mean_depth / 500.0 * std::sqrt(1.5);
  const double final_rms = AlignedPointRms(s.start, s.truth);
  EXPECT_LT(final_rms, 2.0 * expected) << "start " << start_rms;
  EXPECT_LT(final_rms, start_rms / 5.0);
}

TEST(BundleAdjuster, SolverConfigurationsReachTheSameCost) {
  // STYLE.md 6: compare configurations by final cost.
  std::vector<double> costs;
  for (const bool analytic : {true, false}) {
    for (const auto solver : {ceres::DENSE_SCHUR, ceres::SPARSE_SCHUR, ceres::ITERATIVE_SCHUR}) {
      SCOPED_TRACE(std::string(ceres::LinearSolverTypeToString(solver)) +
                   (analytic ? " analytic" : " autodiff"));
      NoisyScene s = MakeScene(0.0, 150);
      BundleAdjusterOptions options;
      options.linear_solver = solver;
      options.use_analytic_jacobians = analytic;
      options.max_iterations = 100;
      options.function_tolerance = 1e-10;
      options.gradient_tolerance = 1e-10;
      options.parameter_tolerance = 1e-10;
      const BundleAdjusterSummary summary = SolveBal(&s.start, options);
      EXPECT_NE(summary.termination, "FAILURE") << summary.ceres_report;
      costs.push_back(summary.final_cost);
    }
  }
  // The native engine and Ceres on the same DENSE_SCHUR problem.
  for (const auto engine : {BundleAdjusterEngine::kCeres, BundleAdjusterEngine::kNative}) {
    SCOPED_TRACE(ToString(engine));
    NoisyScene s = MakeScene(0.0, 150);
    BundleAdjusterOptions options;
    options.engine = engine;
    options.max_iterations = 100;
    options.function_tolerance = 1e-10;
    options.gradient_tolerance = 1e-10;
    options.parameter_tolerance = 1e-10;
    const BundleAdjusterSummary summary = SolveBal(&s.start, options);
    EXPECT_EQ(summary.engine, ToString(engine));
    EXPECT_NEAR(summary.final_cost, BalCost(s.start), 1e-9 * summary.final_cost);
    costs.push_back(summary.final_cost);
  }
  for (const double c : costs) EXPECT_NEAR(c, costs[0], 1e-6 * costs[0]);
}

TEST(BundleAdjuster, NativeEngineHoldsConstantBlocksAndRejectsUnsupportedOptions) {
  for (const auto engine : {BundleAdjusterEngine::kCeres, BundleAdjusterEngine::kNative}) {
    SCOPED_TRACE(ToString(engine));
    NoisyScene s = MakeScene();
    const std::vector<double> initial = s.start.cameras;
    BundleAdjusterOptions options;
    options.engine = engine;
    options.constant_cameras = {2};
    options.constant_intrinsics = true;
    const BundleAdjusterSummary summary = SolveBal(&s.start, options);
    EXPECT_LT(summary.final_cost, 0.01 * summary.initial_cost);
    for (int i = 0; i < s.start.num_cameras(); ++i) {
      for (int c = 0; c < kBalCameraSize; ++c) {
        if (i == 2 || c >= 6) {
          EXPECT_EQ(s.start.camera(i)[c], initial[kBalCameraSize * i + c]) << i << " " << c;
        }
      }
    }
  }
  BundleAdjusterOptions native;
  native.engine = BundleAdjusterEngine::kNative;
  native.loss = BundleAdjusterLoss::kHuber;
  EXPECT_THROW(native.Check(), std::invalid_argument);
  native.loss = BundleAdjusterLoss::kTrivial;
  native.linear_solver = ceres::SPARSE_SCHUR;
  EXPECT_THROW(native.Check(), std::invalid_argument);
  EXPECT_EQ(BundleAdjusterEngineFromString("native"), BundleAdjusterEngine::kNative);
  EXPECT_THROW(BundleAdjusterEngineFromString("g2o"), std::invalid_argument);
}

TEST(BundleAdjuster, RobustLossResistsOutliers) {
  NoisyScene plain = MakeScene(0.05, 200);
  NoisyScene robust = plain;
  BundleAdjusterOptions options;
  options.max_iterations = 25;
  SolveBal(&plain.start, options);
  options.loss = BundleAdjusterLoss::kCauchy;
  options.loss_scale = 2.0 * kPixelSigma;
  SolveBal(&robust.start, options);
  const double plain_rms = AlignedPointRms(plain.start, plain.truth);
  const double robust_rms = AlignedPointRms(robust.start, robust.truth);
  EXPECT_LT(robust_rms, 0.5 * plain_rms);
}

TEST(BundleAdjuster, OptionsCheckNamesTheField) {
  auto expect_field = [](const BundleAdjusterOptions& options, const std::string& field) {
    try {
      options.Check();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(field));
    }
  };
  BundleAdjusterOptions o;
  EXPECT_NO_THROW(o.Check());
  o.linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
  expect_field(o, "linear_solver");
  o = {};
  o.loss_scale = 0.0;
  expect_field(o, "loss_scale");
  o = {};
  o.num_threads = 0;
  expect_field(o, "num_threads");
  o = {};
  o.max_iterations = -1;
  expect_field(o, "max_iterations");
  o = {};
  o.function_tolerance = -1.0;
  expect_field(o, "function_tolerance");
  o = {};
  o.preconditioner = ceres::IDENTITY;
  expect_field(o, "preconditioner");

  EXPECT_EQ(BundleAdjusterLossFromString("cauchy"), BundleAdjusterLoss::kCauchy);
  EXPECT_STREQ(ToString(BundleAdjusterLoss::kHuber), "huber");
  EXPECT_THROW(BundleAdjusterLossFromString("tukey"), std::invalid_argument);

  NoisyScene s = MakeScene();
  BundleAdjusterOptions bad_camera;
  bad_camera.constant_cameras = {99};
  EXPECT_THROW(SolveBal(&s.start, bad_camera), std::invalid_argument);
  EXPECT_THROW(SolveBal(nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::backend
