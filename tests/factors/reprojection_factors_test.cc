#include "cairn/factors/reprojection_factors.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/factors/pose_manifold.h"
#include "common/jacobian_check.h"

namespace cairn::factors {
namespace {

using test::ParameterBlocks;
using test::ToVector;

constexpr int kTrials = 100;
constexpr double kGradientPrecision = 1e-6;
constexpr double kAgreeTolerance = 1e-9;
constexpr double kPi = 3.14159265358979323846;

// ---- Camera models under test ----------------------------------------------------------------

template <typename Model>
struct ModelTraits;

template <>
struct ModelTraits<PinholeModel> {
  static ModelIntrinsics<PinholeModel> Intrinsics() {
    ModelIntrinsics<PinholeModel> k;
    k << 458.654, 457.296, 367.215, 248.375;
    return k;
  }
};

// EuRoC cam0 (Kalibr pinhole-radtan).
template <>
struct ModelTraits<RadialTangentialModel> {
  static ModelIntrinsics<RadialTangentialModel> Intrinsics() {
    ModelIntrinsics<RadialTangentialModel> k;
    k << 458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05;
    return k;
  }
};

// TUM RGB-D fr1 (OpenCV's 5 coefficients).
template <>
struct ModelTraits<RadialTangentialK3Model> {
  static ModelIntrinsics<RadialTangentialK3Model> Intrinsics() {
    ModelIntrinsics<RadialTangentialK3Model> k;
    k << 517.3, 516.5, 318.6, 255.3, 0.2624, -0.9531, -0.0054, 0.0026, 1.1633;
    return k;
  }
};

// A wide-angle lens with OpenCV's rational model.
template <>
struct ModelTraits<RationalModel> {
  static ModelIntrinsics<RationalModel> Intrinsics() {
    ModelIntrinsics<RationalModel> k;
    k << 450.0, 452.0, 639.5, 399.5, 0.1, 0.002, 0.0004, -0.0003, 1e-4, 0.6, 0.01, 5e-4;
    return k;
  }
};

// TUM-VI cam0 (Kalibr pinhole-equi).
template <>
struct ModelTraits<EquidistantModel> {
  static ModelIntrinsics<EquidistantModel> Intrinsics() {
    ModelIntrinsics<EquidistantModel> k;
    k << 190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504,
        0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202,
        0.00020293673591811182;
    return k;
  }
};

// A random point in the camera frame well inside the domain of every model: 1 to 6 m ahead and at
// most ~30 degrees off the optical axis.
Eigen::Vector3d RandomPointInCam(std::mt19937& rng) {
  std::uniform_real_distribution<double> depth(1.0, 6.0);
  std::uniform_real_distribution<double> slope(-0.4, 0.4);
  const double z = depth(rng);
  return {slope(rng) * z, slope(rng) * z, z};
}

Eigen::Vector2d RandomPixelNoise(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 2.0);
  return {n(rng), n(rng)};
}

template <typename Model>
Eigen::Vector2d ProjectOrDie(const ModelIntrinsics<Model>& k, const Eigen::Vector3d& p) {
  Eigen::Vector2d uv;
  EXPECT_TRUE(Model::Project(k.data(), p.data(), uv.data())) << p.transpose();
  return uv;
}

// Residuals (and optionally the ambient Jacobians) of `cost` at `parameters`.
bool Evaluate(const ceres::CostFunction& cost, const ParameterBlocks& parameters,
              Eigen::VectorXd* residuals, std::vector<Eigen::MatrixXd>* jacobians = nullptr) {
  std::vector<const double*> params;
  for (const auto& p : parameters) params.push_back(p.data());
  residuals->resize(cost.num_residuals());
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> storage;
  std::vector<double*> ptrs;
  if (jacobians != nullptr) {
    for (int size : cost.parameter_block_sizes()) storage.emplace_back(cost.num_residuals(), size);
    for (auto& s : storage) ptrs.push_back(s.data());
  }
  const bool ok =
      cost.Evaluate(params.data(), residuals->data(), jacobians != nullptr ? ptrs.data() : nullptr);
  if (ok && jacobians != nullptr) jacobians->assign(storage.begin(), storage.end());
  return ok;
}

SE3d Translation(double x, double y, double z) { return SE3d(SO3d(), Eigen::Vector3d(x, y, z)); }
SE3d RotationAbout(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& t) {
  return SE3d(SO3d::Exp(axis.normalized() * angle), t);
}

ModelIntrinsics<PinholeModel> HandIntrinsics() {
  ModelIntrinsics<PinholeModel> k;
  k << 500.0, 400.0, 320.0, 240.0;  // fx, fy, cx, cy
  return k;
}

const SE3Manifold kSE3;

// The shared gradient check (Ridders' initial step 1e-3, per-block tolerance) for every model.
template <typename Model>
void ExpectGradientsMatchNumeric(const ceres::CostFunction& cost,
                                 const std::vector<const ceres::Manifold*>& manifolds,
                                 const ParameterBlocks& parameters) {
  EXPECT_GRADIENT_CHECK(cost, manifolds, parameters, kGradientPrecision);
}

// ---- Nominal values by hand (pinhole) ----------------------------------------------------------

TEST(MonoReprojectionNominal, OpticalAxisProjectsToPrincipalPoint) {
  // Body at (1, 2, 3), camera = body: p_w = (1, 2, 5) is 2 m ahead on the optical axis.
  const MonoReprojectionCostFunction<PinholeModel> cost(HandIntrinsics(), SE3d(), {321.0, 238.0});
  Eigen::VectorXd r;
  ASSERT_TRUE(Evaluate(cost, {ToVector(Translation(1, 2, 3)), {1.0, 2.0, 5.0}}, &r));
  EXPECT_NEAR(r[0], 320.0 - 321.0, 1e-12);
  EXPECT_NEAR(r[1], 240.0 - 238.0, 1e-12);
}

TEST(MonoReprojectionNominal, KnownOffsetWithRotatedPoseAndExtrinsics) {
  // world_from_body = Rz(90 deg), t = (0, 0, 1): p_b = Rz(-90) (p_w - t); with p_w = (0.25, 0.5,
  // 3): p_b = (0.5, -0.25, 2). body_from_cam = translation (0, 0, -1): p_c = p_b + (0, 0, 1) =
  // (0.5, -0.25, 3). u = 320 + 500 * 0.5 / 3, v = 240 - 400 * 0.25 / 3.
  const SE3d world_from_body = RotationAbout({0, 0, 1}, kPi / 2, {0, 0, 1});
  const SE3d body_from_cam = Translation(0, 0, -1);
  const MonoReprojectionCostFunction<PinholeModel> cost(HandIntrinsics(), body_from_cam, {0, 0});
  Eigen::VectorXd r;
  ASSERT_TRUE(Evaluate(cost, {ToVector(world_from_body), {0.25, 0.5, 3.0}}, &r));
  EXPECT_NEAR(r[0], 320.0 + 250.0 / 3.0, 1e-9);
  EXPECT_NEAR(r[1], 240.0 - 100.0 / 3.0, 1e-9);
}

TEST(MonoReprojectionNominal, RotatedExtrinsics) {
  // body_from_cam = Rx(-90 deg): the camera's optical axis z is the body's +y axis
  // (R_bc e_z = (0, 1, 0)), its x axis the body's x axis and its y axis the body's -z axis.
  // p_b = (0.5, 2, 0.25) -> p_c = (0.5, -0.25, 2): u = 320 + 125, v = 240 - 50.
  const SE3d body_from_cam = RotationAbout({1, 0, 0}, -kPi / 2, {0, 0, 0});
  ASSERT_TRUE((body_from_cam * Eigen::Vector3d(0.5, -0.25, 2.0))
                  .isApprox(Eigen::Vector3d(0.5, 2.0, 0.25), 1e-12));
  const MonoReprojectionCostFunction<PinholeModel> cost(HandIntrinsics(), body_from_cam, {0, 0});
  Eigen::VectorXd r;
  ASSERT_TRUE(Evaluate(cost, {ToVector(SE3d()), {0.5, 2.0, 0.25}}, &r));
  EXPECT_NEAR(r[0], 445.0, 1e-9);
  EXPECT_NEAR(r[1], 190.0, 1e-9);
}

TEST(InverseDepthReprojectionNominal, BaselineShiftsTheImage) {
  // z = 1 ray (0, 0, 1), rho = 0.5: p_hc = (0, 0, 2). The target body is 0.2 m to the right:
  // p_tc = (-0.2, 0, 2), u = 320 - 500 * 0.1 = 270.
  const InverseDepthReprojectionCostFunction<PinholeModel> cost(HandIntrinsics(), SE3d(), SE3d(),
                                                                {0.0, 0.0, 1.0}, {0.0, 0.0});
  Eigen::VectorXd r;
  ASSERT_TRUE(Evaluate(cost, {ToVector(SE3d()), ToVector(Translation(0.2, 0, 0)), {0.5}}, &r));
  EXPECT_NEAR(r[0], 270.0, 1e-9);
  EXPECT_NEAR(r[1], 240.0, 1e-9);
  // rho < 0 is the projective continuation pi(f + rho t), t = (-0.2, 0, 0): u = 320 + 500 * 0.1.
  ASSERT_TRUE(Evaluate(cost, {ToVector(SE3d()), ToVector(Translation(0.2, 0, 0)), {-0.5}}, &r));
  EXPECT_NEAR(r[0], 370.0, 1e-9);
  EXPECT_NEAR(r[1], 240.0, 1e-9);
  // rho = 0: a point at infinity, the baseline does not matter.
  ASSERT_TRUE(Evaluate(cost, {ToVector(SE3d()), ToVector(Translation(0.2, 0, 0)), {0.0}}, &r));
  EXPECT_NEAR(r[0], 320.0, 1e-9);
  EXPECT_NEAR(r[1], 240.0, 1e-9);
}

TEST(InverseDepthReprojectionNominal, UnitBearingAndRigCameras) {
  // Unit bearing (0.6, 0, 0.8), rho = 0.5 (inverse distance): p_hc = (1.2, 0, 1.6). Host and
  // target keyframes at the same pose (two different blocks); the target camera is the rig's
  // right camera, body_from_target_cam = translation (0.4, 0, 0): p_tc = (0.8, 0, 1.6),
  // u = 320 + 500 * 0.5 = 570.
  const InverseDepthReprojectionCostFunction<PinholeModel> cost(
      HandIntrinsics(), SE3d(), Translation(0.4, 0, 0), {0.6, 0.0, 0.8}, {570.0, 239.0});
  Eigen::VectorXd r;
  const SE3d pose = RotationAbout({1, 2, 3}, 0.7, {1, -2, 0.5});
  ASSERT_TRUE(Evaluate(cost, {ToVector(pose), ToVector(pose), {0.5}}, &r));
  EXPECT_NEAR(r[0], 0.0, 1e-9);
  EXPECT_NEAR(r[1], 1.0, 1e-9);
}

TEST(StereoReprojectionNominal, RectifiedDisparity) {
  // Rectified pair with a 0.1 m baseline: disparity = fx b / z = 500 * 0.1 / 2 = 25 pixels.
  const StereoReprojectionCostFunction<PinholeModel> cost(HandIntrinsics(), SE3d(),
                                                          HandIntrinsics(), Translation(0.1, 0, 0),
                                                          {320.0, 240.0}, {300.0, 241.0});
  Eigen::VectorXd r;
  ASSERT_TRUE(Evaluate(cost, {ToVector(SE3d()), {0.0, 0.0, 2.0}}, &r));
  EXPECT_NEAR(r[0], 0.0, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  EXPECT_NEAR(r[2], 295.0 - 300.0, 1e-9);
  EXPECT_NEAR(r[3], 240.0 - 241.0, 1e-9);
}

TEST(StereoReprojectionNominal, DifferentIntrinsicsPerCamera) {
  ModelIntrinsics<PinholeModel> right;
  right << 600.0, 600.0, 300.0, 200.0;
  const StereoReprojectionCostFunction<PinholeModel> cost(
      HandIntrinsics(), SE3d(), right, Translation(0.1, 0, 0), {0.0, 0.0}, {0.0, 0.0});
  Eigen::VectorXd r;
  // p_L = (0.5, -0.25, 2), p_R = (0.4, -0.25, 2).
  ASSERT_TRUE(Evaluate(cost, {ToVector(SE3d()), {0.5, -0.25, 2.0}}, &r));
  EXPECT_NEAR(r[0], 445.0, 1e-9);
  EXPECT_NEAR(r[1], 190.0, 1e-9);
  EXPECT_NEAR(r[2], 300.0 + 120.0, 1e-9);
  EXPECT_NEAR(r[3], 200.0 - 75.0, 1e-9);
}

TEST(DepthReprojectionNominal, PixelAndMetricRows) {
  const DepthReprojectionCostFunction<PinholeModel> cost(HandIntrinsics(), SE3d(), {440.0, 190.0},
                                                         1.9);
  Eigen::VectorXd r;
  ASSERT_TRUE(Evaluate(cost, {ToVector(Translation(0, 0, -1)), {0.5, -0.25, 1.0}}, &r));
  EXPECT_NEAR(r[0], 5.0, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  EXPECT_NEAR(r[2], 0.1, 1e-12);  // metres: z_c = 2
}

// ---- Typed tests over every camera model -------------------------------------------------------

template <typename Model>
class ReprojectionFactorsTest : public ::testing::Test {
 protected:
  const ModelIntrinsics<Model> intrinsics_ = ModelTraits<Model>::Intrinsics();
};

using CameraModels = ::testing::Types<PinholeModel, RadialTangentialModel, RadialTangentialK3Model,
                                      RationalModel, EquidistantModel>;
TYPED_TEST_SUITE(ReprojectionFactorsTest, CameraModels);

TYPED_TEST(ReprojectionFactorsTest, MonoGradientCheckAndAutoDiffAgreement) {
  using Model = TypeParam;
  std::mt19937 rng(101);
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE(testing::Message() << Model::kName << ", seed 101, trial " << trial);
    const SE3d world_from_body = test::RandomPose(rng);
    const SE3d body_from_cam = test::RandomPose(rng, 0.3);
    const Eigen::Vector3d point_in_cam = RandomPointInCam(rng);
    const Eigen::Vector3d point_in_world = world_from_body * (body_from_cam * point_in_cam);
    const Eigen::Vector2d uv =
        ProjectOrDie<Model>(this->intrinsics_, point_in_cam) + RandomPixelNoise(rng);
    const MonoReprojectionCostFunction<Model> analytic(this->intrinsics_, body_from_cam, uv);
    const auto autodiff =
        MonoReprojectionError<Model>::Create(this->intrinsics_, body_from_cam, uv);
    const ParameterBlocks params = {ToVector(world_from_body),
                                    {point_in_world.x(), point_in_world.y(), point_in_world.z()}};
    const std::vector<const ceres::Manifold*> manifolds = {&kSE3, nullptr};
    ExpectGradientsMatchNumeric<Model>(analytic, manifolds, params);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
}

TYPED_TEST(ReprojectionFactorsTest, InverseDepthGradientCheckAndAutoDiffAgreement) {
  using Model = TypeParam;
  std::mt19937 rng(202);
  int checked_at_infinity = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE(testing::Message() << Model::kName << ", seed 202, trial " << trial);
    const SE3d body_from_host_cam = test::RandomPose(rng, 0.2);
    const SE3d body_from_target_cam = test::RandomPose(rng, 0.2);
    const SE3d world_from_host = test::RandomPose(rng);
    // A keyframe pair as tracking produces it: the target camera within ~0.3 m and 0.2 rad of the
    // host camera, and the landmark 1.5 to 2.5 m ahead of the host camera. (The gradient checker
    // uses Ridders' method, whose first steps are +-0.32 on every coordinate: a wide baseline or
    // rho < 0.32 would take its probes out of the camera's domain.)
    const SE3d host_cam_from_target_cam(test::RandomRotation(rng, 0.2),
                                        test::RandomVector3(rng, 0.3));
    const SE3d world_from_target = world_from_host * body_from_host_cam * host_cam_from_target_cam *
                                   body_from_target_cam.Inverse();
    std::uniform_real_distribution<double> depth(1.5, 2.5);
    std::uniform_real_distribution<double> slope(-0.3, 0.3);
    const double z = depth(rng);
    const Eigen::Vector3d point_in_host_cam(slope(rng) * z, slope(rng) * z, z);
    const Eigen::Vector3d point_in_target_cam =
        host_cam_from_target_cam.Inverse() * point_in_host_cam;
    // Alternate unit bearings (rho = 1 / distance) and z = 1 rays (rho = 1 / depth).
    const bool unit = trial % 2 == 0;
    const double scale = unit ? point_in_host_cam.norm() : point_in_host_cam.z();
    const Eigen::Vector3d bearing = point_in_host_cam / scale;
    const Eigen::Vector2d uv =
        ProjectOrDie<Model>(this->intrinsics_, point_in_target_cam) + RandomPixelNoise(rng);
    const InverseDepthReprojectionCostFunction<Model> analytic(
        this->intrinsics_, body_from_host_cam, body_from_target_cam, bearing, uv);
    const auto autodiff = InverseDepthReprojectionError<Model>::Create(
        this->intrinsics_, body_from_host_cam, body_from_target_cam, bearing, uv);
    const ParameterBlocks params = {
        ToVector(world_from_host), ToVector(world_from_target), {1.0 / scale}};
    const std::vector<const ceres::Manifold*> manifolds = {&kSE3, &kSE3, nullptr};
    // The state is consistent: without the pixel noise the residual would vanish.
    Eigen::VectorXd r;
    ASSERT_TRUE(Evaluate(analytic, params, &r));
    EXPECT_TRUE(r.isApprox(ProjectOrDie<Model>(this->intrinsics_, point_in_target_cam) - uv, 1e-6))
        << r.transpose();
    ExpectGradientsMatchNumeric<Model>(analytic, manifolds, params);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
    // A point at infinity (rho = 0): the analytic Jacobians still match autodiff.
    // (The direction may leave the target's domain when the baseline is large: both then fail.)
    ParameterBlocks at_infinity = params;
    at_infinity[2][0] = 0.0;
    Eigen::VectorXd r_inf;
    const bool finite_ok = Evaluate(analytic, at_infinity, &r_inf);
    EXPECT_EQ(finite_ok, Evaluate(*autodiff, at_infinity, &r_inf));
    if (finite_ok) {
      ++checked_at_infinity;
      EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, at_infinity, kAgreeTolerance);
    }
  }
  EXPECT_GT(checked_at_infinity, kTrials / 2);
}

TYPED_TEST(ReprojectionFactorsTest, StereoGradientCheckAndAutoDiffAgreement) {
  using Model = TypeParam;
  std::mt19937 rng(303);
  int checked = 0;
  for (int trial = 0; checked < kTrials && trial < 10 * kTrials; ++trial) {
    SCOPED_TRACE(testing::Message() << Model::kName << ", seed 303, trial " << trial);
    // A general (unrectified) rig: the right camera ~0.1-0.3 m from the left, slightly rotated.
    const SE3d body_from_left = test::RandomPose(rng, 0.3);
    const SE3d left_from_right(test::RandomRotation(rng, 0.15),
                               Eigen::Vector3d(0.2, 0.0, 0.0) + test::RandomVector3(rng, 0.1));
    const SE3d body_from_right = body_from_left * left_from_right;
    const SE3d world_from_body = test::RandomPose(rng);
    Eigen::Vector3d point_in_left = RandomPointInCam(rng);
    point_in_left *= 1.5;  // 1.5 to 9 m: in front of both cameras
    const Eigen::Vector3d point_in_right = left_from_right.Inverse() * point_in_left;
    Eigen::Vector2d uv_left, uv_right;
    if (!Model::Project(this->intrinsics_.data(), point_in_left.data(), uv_left.data()) ||
        !Model::Project(this->intrinsics_.data(), point_in_right.data(), uv_right.data()) ||
        point_in_right.z() < 1.0) {
      continue;
    }
    ++checked;
    uv_left += RandomPixelNoise(rng);
    uv_right += RandomPixelNoise(rng);
    ModelIntrinsics<Model> right_intrinsics = this->intrinsics_;
    right_intrinsics.template head<4>() *= 1.05;  // a different right camera
    const Eigen::Vector3d point_in_world = world_from_body * (body_from_left * point_in_left);
    const StereoReprojectionCostFunction<Model> analytic(
        this->intrinsics_, body_from_left, right_intrinsics, body_from_right, uv_left, uv_right);
    const auto autodiff = StereoReprojectionError<Model>::Create(
        this->intrinsics_, body_from_left, right_intrinsics, body_from_right, uv_left, uv_right);
    const ParameterBlocks params = {ToVector(world_from_body),
                                    {point_in_world.x(), point_in_world.y(), point_in_world.z()}};
    const std::vector<const ceres::Manifold*> manifolds = {&kSE3, nullptr};
    ExpectGradientsMatchNumeric<Model>(analytic, manifolds, params);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
  EXPECT_EQ(checked, kTrials);
}

TYPED_TEST(ReprojectionFactorsTest, DepthGradientCheckAndAutoDiffAgreement) {
  using Model = TypeParam;
  std::mt19937 rng(404);
  std::normal_distribution<double> depth_noise(0.0, 0.02);
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE(testing::Message() << Model::kName << ", seed 404, trial " << trial);
    const SE3d world_from_body = test::RandomPose(rng);
    const SE3d body_from_cam = test::RandomPose(rng, 0.3);
    const Eigen::Vector3d point_in_cam = RandomPointInCam(rng);
    const Eigen::Vector3d point_in_world = world_from_body * (body_from_cam * point_in_cam);
    const Eigen::Vector2d uv =
        ProjectOrDie<Model>(this->intrinsics_, point_in_cam) + RandomPixelNoise(rng);
    const double depth = point_in_cam.z() + depth_noise(rng);
    const DepthReprojectionCostFunction<Model> analytic(this->intrinsics_, body_from_cam, uv,
                                                        depth);
    const auto autodiff =
        DepthReprojectionError<Model>::Create(this->intrinsics_, body_from_cam, uv, depth);
    const ParameterBlocks params = {ToVector(world_from_body),
                                    {point_in_world.x(), point_in_world.y(), point_in_world.z()}};
    const std::vector<const ceres::Manifold*> manifolds = {&kSE3, nullptr};
    ExpectGradientsMatchNumeric<Model>(analytic, manifolds, params);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
}

// A point directly behind the camera is outside every model's domain (the equidistant model sees
// up to 135 degrees off axis, not 180).
TYPED_TEST(ReprojectionFactorsTest, BehindTheCameraReturnsFalse) {
  using Model = TypeParam;
  const Eigen::Vector2d uv(300.0, 200.0);
  const ParameterBlocks behind = {ToVector(SE3d()), {0.0, 0.1, -2.0}};
  const ParameterBlocks ahead = {ToVector(SE3d()), {0.0, 0.1, 2.0}};
  const MonoReprojectionCostFunction<Model> mono(this->intrinsics_, SE3d(), uv);
  const auto mono_ad = MonoReprojectionError<Model>::Create(this->intrinsics_, SE3d(), uv);
  const DepthReprojectionCostFunction<Model> depth(this->intrinsics_, SE3d(), uv, 2.0);
  const auto depth_ad = DepthReprojectionError<Model>::Create(this->intrinsics_, SE3d(), uv, 2.0);
  // Stereo: the right camera is turned around (Ry(180 deg)), so a point ahead of the left camera
  // is behind the right one.
  const SE3d turned = RotationAbout({0, 1, 0}, kPi, {0.1, 0, 0});
  const StereoReprojectionCostFunction<Model> stereo(this->intrinsics_, SE3d(), this->intrinsics_,
                                                     turned, uv, uv);
  const auto stereo_ad = StereoReprojectionError<Model>::Create(this->intrinsics_, SE3d(),
                                                                this->intrinsics_, turned, uv, uv);
  const StereoReprojectionCostFunction<Model> stereo_ok(
      this->intrinsics_, SE3d(), this->intrinsics_, Translation(0.1, 0, 0), uv, uv);
  Eigen::VectorXd r;
  std::vector<Eigen::MatrixXd> J;
  for (const ceres::CostFunction* cost :
       {static_cast<const ceres::CostFunction*>(&mono),
        static_cast<const ceres::CostFunction*>(mono_ad.get()),
        static_cast<const ceres::CostFunction*>(&depth),
        static_cast<const ceres::CostFunction*>(depth_ad.get())}) {
    EXPECT_TRUE(Evaluate(*cost, ahead, &r, &J));
    EXPECT_FALSE(Evaluate(*cost, behind, &r));
    EXPECT_FALSE(Evaluate(*cost, behind, &r, &J));
  }
  EXPECT_TRUE(Evaluate(stereo_ok, ahead, &r, &J));
  EXPECT_FALSE(Evaluate(stereo_ok, behind, &r, &J));
  EXPECT_FALSE(Evaluate(stereo, ahead, &r));
  EXPECT_FALSE(Evaluate(stereo, ahead, &r, &J));
  EXPECT_FALSE(Evaluate(*stereo_ad, ahead, &r, &J));

  // Inverse depth: behind the target camera (target turned around), a non-finite rho.
  const InverseDepthReprojectionCostFunction<Model> inv(this->intrinsics_, SE3d(), SE3d(),
                                                        {0.0, 0.1, 1.0}, uv);
  const auto inv_ad = InverseDepthReprojectionError<Model>::Create(this->intrinsics_, SE3d(),
                                                                   SE3d(), {0.0, 0.1, 1.0}, uv);
  for (const ceres::CostFunction* cost : {static_cast<const ceres::CostFunction*>(&inv),
                                          static_cast<const ceres::CostFunction*>(inv_ad.get())}) {
    EXPECT_TRUE(
        Evaluate(*cost, {ToVector(SE3d()), ToVector(Translation(0.1, 0, 0)), {0.5}}, &r, &J));
    EXPECT_FALSE(Evaluate(*cost, {ToVector(SE3d()), ToVector(turned), {0.5}}, &r, &J));
    EXPECT_FALSE(Evaluate(*cost, {ToVector(SE3d()), ToVector(SE3d()), {std::nan("")}}, &r));
  }
}

// Residual-only evaluation and partial Jacobian requests give the same numbers as the full one.
TYPED_TEST(ReprojectionFactorsTest, PartialJacobianRequests) {
  using Model = TypeParam;
  std::mt19937 rng(505);
  const SE3d world_from_body = test::RandomPose(rng);
  const SE3d body_from_cam = test::RandomPose(rng, 0.3);
  const Eigen::Vector3d point_in_world = world_from_body * (body_from_cam * RandomPointInCam(rng));
  const MonoReprojectionCostFunction<Model> cost(this->intrinsics_, body_from_cam, {100.0, 50.0});
  const std::vector<double> pose = ToVector(world_from_body);
  const double* params[2] = {pose.data(), point_in_world.data()};
  Eigen::Vector2d r_full, r_only, r_partial;
  Eigen::Matrix<double, 2, 7, Eigen::RowMajor> J_pose, J_pose_partial;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
  double* full[2] = {J_pose.data(), J_point.data()};
  double* partial[2] = {J_pose_partial.data(), nullptr};
  ASSERT_TRUE(cost.Evaluate(params, r_full.data(), full));
  ASSERT_TRUE(cost.Evaluate(params, r_only.data(), nullptr));
  ASSERT_TRUE(cost.Evaluate(params, r_partial.data(), partial));
  EXPECT_EQ(r_full, r_only);
  EXPECT_EQ(r_full, r_partial);
  EXPECT_EQ(J_pose, J_pose_partial);
}

// The equidistant model sees beyond 90 degrees: points with z < 0 are inside its domain and the
// factors' Jacobians hold there too.
TEST(EquidistantReprojection, PointsBeyondNinetyDegrees) {
  const ModelIntrinsics<EquidistantModel> k = ModelTraits<EquidistantModel>::Intrinsics();
  std::mt19937 rng(707);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * kPi);
  std::uniform_real_distribution<double> off_axis(1.7, 2.0);  // 97 to 115 degrees
  std::uniform_real_distribution<double> distance(1.5, 4.0);
  for (int trial = 0; trial < kTrials; ++trial) {
    SCOPED_TRACE(testing::Message() << "seed 707, trial " << trial);
    const double theta = off_axis(rng);
    const double phi = angle(rng);
    const Eigen::Vector3d point_in_cam =
        distance(rng) * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                        std::sin(theta) * std::sin(phi), std::cos(theta));
    ASSERT_LT(point_in_cam.z(), 0.0);
    const SE3d world_from_body = test::RandomPose(rng);
    const SE3d body_from_cam = test::RandomPose(rng, 0.3);
    const Eigen::Vector3d point_in_world = world_from_body * (body_from_cam * point_in_cam);
    const Eigen::Vector2d uv = ProjectOrDie<EquidistantModel>(k, point_in_cam);
    const MonoReprojectionCostFunction<EquidistantModel> analytic(k, body_from_cam, uv);
    const auto autodiff = MonoReprojectionError<EquidistantModel>::Create(k, body_from_cam, uv);
    const ParameterBlocks params = {ToVector(world_from_body),
                                    {point_in_world.x(), point_in_world.y(), point_in_world.z()}};
    const std::vector<const ceres::Manifold*> manifolds = {&kSE3, nullptr};
    Eigen::VectorXd r;
    ASSERT_TRUE(Evaluate(analytic, params, &r));
    EXPECT_LT(r.norm(), 1e-6);
    EXPECT_COST_FUNCTIONS_AGREE(analytic, *autodiff, manifolds, params, kAgreeTolerance);
  }
}

// ---- Whitening factories -----------------------------------------------------------------------

TYPED_TEST(ReprojectionFactorsTest, WhitenedFactoriesScaleByInverseSigma) {
  using Model = TypeParam;
  std::mt19937 rng(606);
  const SE3d world_from_body = test::RandomPose(rng);
  const SE3d body_from_cam = test::RandomPose(rng, 0.3);
  const SE3d body_from_right = body_from_cam * Translation(0.1, 0.0, 0.0);
  const Eigen::Vector3d point_in_cam = RandomPointInCam(rng);
  const Eigen::Vector3d point_in_world = world_from_body * (body_from_cam * point_in_cam);
  const ParameterBlocks params = {ToVector(world_from_body),
                                  {point_in_world.x(), point_in_world.y(), point_in_world.z()}};
  const Eigen::Vector2d uv(310.0, 220.0);
  const Eigen::Vector2d uv_right(290.0, 221.0);
  const double depth = point_in_cam.z() + 0.1;
  Eigen::VectorXd raw, weighted;
  std::vector<Eigen::MatrixXd> J_raw, J_weighted;
  auto expect_scaled = [&](const ceres::CostFunction& unwhitened,
                           const ceres::CostFunction& whitened, const ParameterBlocks& p,
                           const Eigen::VectorXd& inverse_sigmas) {
    ASSERT_TRUE(Evaluate(unwhitened, p, &raw, &J_raw));
    ASSERT_TRUE(Evaluate(whitened, p, &weighted, &J_weighted));
    EXPECT_TRUE(weighted.isApprox(inverse_sigmas.asDiagonal() * raw, 1e-14))
        << weighted.transpose() << " vs " << raw.transpose();
    for (size_t i = 0; i < J_raw.size(); ++i) {
      EXPECT_TRUE(J_weighted[i].isApprox(inverse_sigmas.asDiagonal() * J_raw[i], 1e-14));
    }
  };

  const MonoReprojectionCostFunction<Model> mono(this->intrinsics_, body_from_cam, uv);
  expect_scaled(mono, *MakeMonoReprojectionFactor<Model>(this->intrinsics_, body_from_cam, uv, 2.0),
                params, Eigen::Vector2d(0.5, 0.5));
  expect_scaled(mono,
                *MakeMonoReprojectionFactor<Model>(this->intrinsics_, body_from_cam, uv,
                                                   Eigen::Vector2d(4.0, 9.0).asDiagonal()),
                params, Eigen::Vector2d(0.5, 1.0 / 3.0));

  const StereoReprojectionCostFunction<Model> stereo(
      this->intrinsics_, body_from_cam, this->intrinsics_, body_from_right, uv, uv_right);
  expect_scaled(
      stereo,
      *MakeStereoReprojectionFactor<Model>(this->intrinsics_, body_from_cam, this->intrinsics_,
                                           body_from_right, uv, uv_right, 0.5),
      params, Eigen::Vector4d::Constant(2.0));
  expect_scaled(stereo,
                *MakeStereoReprojectionFactor<Model>(
                    this->intrinsics_, body_from_cam, this->intrinsics_, body_from_right, uv,
                    uv_right, Eigen::Vector4d(1.0, 4.0, 16.0, 0.25).asDiagonal()),
                params, Eigen::Vector4d(1.0, 0.5, 0.25, 2.0));

  const DepthReprojectionCostFunction<Model> rgbd(this->intrinsics_, body_from_cam, uv, depth);
  expect_scaled(
      rgbd,
      *MakeDepthReprojectionFactor<Model>(this->intrinsics_, body_from_cam, uv, depth, 2.0, 0.05),
      params, Eigen::Vector3d(0.5, 0.5, 20.0));
  expect_scaled(rgbd,
                *MakeDepthReprojectionFactor<Model>(this->intrinsics_, body_from_cam, uv, depth,
                                                    Eigen::Vector3d(4.0, 4.0, 0.01).asDiagonal()),
                params, Eigen::Vector3d(0.5, 0.5, 10.0));

  const Eigen::Vector3d bearing = point_in_cam.normalized();
  const ParameterBlocks inv_params = {ToVector(world_from_body * body_from_cam),
                                      ToVector(world_from_body),
                                      {1.0 / point_in_cam.norm()}};
  const InverseDepthReprojectionCostFunction<Model> inv(this->intrinsics_, SE3d(), body_from_cam,
                                                        bearing, uv);
  expect_scaled(inv,
                *MakeInverseDepthReprojectionFactor<Model>(this->intrinsics_, SE3d(), body_from_cam,
                                                           bearing, uv, 4.0),
                inv_params, Eigen::Vector2d(0.25, 0.25));
  expect_scaled(
      inv,
      *MakeInverseDepthReprojectionFactor<Model>(this->intrinsics_, SE3d(), body_from_cam, bearing,
                                                 uv, Eigen::Vector2d(1.0, 0.25).asDiagonal()),
      inv_params, Eigen::Vector2d(1.0, 2.0));
}

// A full (non-diagonal) covariance is whitened by S with S^T S = covariance^-1.
TEST(ReprojectionFactoriesWhitening, FullCovarianceGivesMahalanobisNorm) {
  Eigen::Matrix2d cov;
  cov << 4.0, 1.0, 1.0, 2.0;
  const auto factor =
      MakeMonoReprojectionFactor<PinholeModel>(HandIntrinsics(), SE3d(), {300.0, 250.0}, cov);
  const MonoReprojectionCostFunction<PinholeModel> raw_cost(HandIntrinsics(), SE3d(),
                                                            {300.0, 250.0});
  const ParameterBlocks params = {ToVector(SE3d()), {0.2, -0.1, 2.0}};
  Eigen::VectorXd raw, weighted;
  ASSERT_TRUE(Evaluate(raw_cost, params, &raw));
  ASSERT_TRUE(Evaluate(*factor, params, &weighted));
  EXPECT_NEAR(weighted.squaredNorm(), raw.dot(cov.inverse() * raw), 1e-9);
}

// ---- Bad input ---------------------------------------------------------------------------------

template <typename F>
std::string ThrownMessage(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument thrown>";
}

TEST(ReprojectionFactorsInput, BadArgumentsThrowNamingTheField) {
  using testing::HasSubstr;
  const auto k = HandIntrinsics();
  const double nan = std::nan("");
  const Eigen::Vector2d uv(1.0, 2.0);
  EXPECT_THAT(ThrownMessage([&] { MakeMonoReprojectionFactor<PinholeModel>(k, SE3d(), uv, 0.0); }),
              HasSubstr("pixel_sigma"));
  EXPECT_THAT(ThrownMessage([&] { MakeMonoReprojectionFactor<PinholeModel>(k, SE3d(), uv, -1.0); }),
              HasSubstr("pixel_sigma"));
  EXPECT_THAT(ThrownMessage([&] { MakeMonoReprojectionFactor<PinholeModel>(k, SE3d(), uv, nan); }),
              HasSubstr("pixel_sigma"));
  EXPECT_THAT(ThrownMessage([&] {
                MakeMonoReprojectionFactor<PinholeModel>(
                    k, SE3d(), uv, Eigen::Matrix2d(-Eigen::Matrix2d::Identity()));
              }),
              HasSubstr("positive definite"));
  EXPECT_THAT(ThrownMessage([&] {
                (void)MonoReprojectionCostFunction<PinholeModel>(k, SE3d(),
                                                                 Eigen::Vector2d(nan, 0.0));
              }),
              HasSubstr("uv_observed"));
  ModelIntrinsics<PinholeModel> bad_k = k;
  bad_k[0] = -500.0;
  EXPECT_THAT(
      ThrownMessage([&] { MonoReprojectionError<PinholeModel>::Create(bad_k, SE3d(), uv); }),
      HasSubstr("fx"));
  bad_k[0] = 500.0;
  bad_k[2] = nan;
  EXPECT_THAT(
      ThrownMessage([&] { MonoReprojectionError<PinholeModel>::Create(bad_k, SE3d(), uv); }),
      HasSubstr("intrinsics"));
  EXPECT_THAT(ThrownMessage([&] {
                MakeDepthReprojectionFactor<PinholeModel>(k, SE3d(), uv, 0.0, 1.0, 0.01);
              }),
              HasSubstr("depth_observed"));
  EXPECT_THAT(ThrownMessage(
                  [&] { MakeDepthReprojectionFactor<PinholeModel>(k, SE3d(), uv, 2.0, 1.0, 0.0); }),
              HasSubstr("depth_sigma"));
  EXPECT_THAT(ThrownMessage([&] {
                (void)InverseDepthReprojectionCostFunction<PinholeModel>(
                    k, SE3d(), SE3d(), Eigen::Vector3d::Zero(), uv);
              }),
              HasSubstr("bearing_in_host_cam"));
  EXPECT_THAT(ThrownMessage([&] {
                (void)StereoReprojectionCostFunction<PinholeModel>(
                    k, SE3d(), k, SE3d(SO3d(), Eigen::Vector3d(nan, 0, 0)), uv, uv);
              }),
              HasSubstr("body_from_right_cam"));
  EXPECT_THAT(ThrownMessage([&] {
                MakeStereoReprojectionFactor<PinholeModel>(k, SE3d(), k, SE3d(), uv,
                                                           Eigen::Vector2d(0, nan), 1.0);
              }),
              HasSubstr("uv_right"));
}

}  // namespace
}  // namespace cairn::factors
