// Camera models: hand-computed projections, domains, project/unproject round trips on the real
// EuRoC (radtan), TUM RGB-D fr1 (radtan5) and TUM-VI (equidistant) calibrations and a wide-angle
// rational camera, analytic Jacobians vs central differences, and the templated (ceres::Jet)
// Project vs ProjectWithJacobian. More on the Brown-Conrady models in
// camera_models_brown_conrady_test.cc, against OpenCV in camera_models_opencv_test.cc.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <ceres/jet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cairn/factors/camera_models.h"

namespace cairn::factors {
namespace {

constexpr double kPi = 3.14159265358979323846;

// EuRoC MAV cam0 (Kalibr pinhole-radtan), 752 x 480.
const std::vector<double> kEurocRadtan = {458.654,     457.296,    367.215,    248.375,
                                          -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
// TUM RGB-D fr1 colour camera (OpenCV's 5 coefficients), 640 x 480.
const std::vector<double> kTumFr1Radtan5 = {517.3,   516.5,   318.6,  255.3, 0.2624,
                                            -0.9531, -0.0054, 0.0026, 1.1633};
// A wide-angle 1280 x 800 camera with OpenCV's rational model (about 150 degrees across the
// diagonal): the corners are 1.6 normalised units from the centre after distortion, 4.6 before.
const std::vector<double> kWideRational = {450.0,  452.0,   639.5, 399.5, 0.1,  0.002,
                                           0.0004, -0.0003, 1e-4,  0.6,   0.01, 5e-4};
// TUM-VI cam0 (Kalibr pinhole-equi), 512 x 512.
const std::vector<double> kTumViEquidistant = {
    190.978, 190.973, 254.932, 256.897, 0.0034823894, 0.000715034, -0.0020532361, 0.000202936};

template <typename Model>
struct Realistic;
template <>
struct Realistic<PinholeModel> {
  static std::vector<double> Params() { return {458.654, 457.296, 367.215, 248.375}; }
  static constexpr int kWidth = 752;
  static constexpr int kHeight = 480;
};
template <>
struct Realistic<RadialTangentialModel> {
  static std::vector<double> Params() { return kEurocRadtan; }
  static constexpr int kWidth = 752;
  static constexpr int kHeight = 480;
};
template <>
struct Realistic<RadialTangentialK3Model> {
  static std::vector<double> Params() { return kTumFr1Radtan5; }
  static constexpr int kWidth = 640;
  static constexpr int kHeight = 480;
};
template <>
struct Realistic<RationalModel> {
  static std::vector<double> Params() { return kWideRational; }
  static constexpr int kWidth = 1280;
  static constexpr int kHeight = 800;
};
template <>
struct Realistic<EquidistantModel> {
  static std::vector<double> Params() { return kTumViEquidistant; }
  static constexpr int kWidth = 512;
  static constexpr int kHeight = 512;
};

// A random point inside the model's domain with the realistic parameters: normalised
// coordinates in [-0.8, 0.8]^2 (pinhole, radtan), or directions up to 2.2 rad off the axis
// (equidistant, so including points behind the camera plane); depth 0.3..5 m.
template <typename Model>
Eigen::Vector3d RandomPoint(std::mt19937& rng) {
  std::uniform_real_distribution<double> depth(0.3, 5.0);
  if constexpr (Model::kType == CameraModelType::kEquidistant) {
    std::uniform_real_distribution<double> theta(0.0, 2.2);
    std::uniform_real_distribution<double> phi(0.0, 2.0 * kPi);
    const double t = theta(rng);
    const double p = phi(rng);
    return depth(rng) *
           Eigen::Vector3d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
  } else {
    std::uniform_real_distribution<double> normalised(-0.8, 0.8);
    const double z = depth(rng);
    return {normalised(rng) * z, normalised(rng) * z, z};
  }
}

// Points that stress the formulas: on and near the optical axis, and (equidistant) 90 degrees off.
template <typename Model>
std::vector<Eigen::Vector3d> SpecialPoints() {
  std::vector<Eigen::Vector3d> points = {
      {0.0, 0.0, 1.5}, {1e-7, -2e-7, 1.0}, {3e-5, 1e-5, 0.8}, {2e-4, -1e-4, 1.2}, {-0.5, 0.3, 2.0}};
  if constexpr (Model::kType == CameraModelType::kEquidistant) {
    points.emplace_back(1.0, 0.5, 0.0);
    points.emplace_back(-0.3, 0.4, -0.2);
  }
  return points;
}

template <typename Model>
std::vector<Eigen::Vector3d> TestPoints(unsigned seed, int count) {
  std::mt19937 rng(seed);
  std::vector<Eigen::Vector3d> points = SpecialPoints<Model>();
  for (int i = 0; i < count; ++i) points.push_back(RandomPoint<Model>(rng));
  return points;
}

template <typename Model>
bool ProjectAnalytic(const std::vector<double>& params, const Eigen::Vector3d& point,
                     Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 3, Eigen::RowMajor>* J_point,
                     Eigen::Matrix<double, 2, Model::kNumParams, Eigen::RowMajor>* J_params) {
  return Model::ProjectWithJacobian(params.data(), point.data(), uv->data(),
                                    J_point ? J_point->data() : nullptr,
                                    J_params ? J_params->data() : nullptr);
}

template <typename Model>
class CameraModelTest : public ::testing::Test {};
using Models = ::testing::Types<PinholeModel, RadialTangentialModel, RadialTangentialK3Model,
                                RationalModel, EquidistantModel>;
TYPED_TEST_SUITE(CameraModelTest, Models);

// ---- Nominal values by hand
// ----------------------------------------------------------------------

TEST(CameraModels, PinholeNominal) {
  const double params[] = {500.0, 400.0, 320.0, 240.0};
  const double point[] = {1.0, 2.0, 4.0};
  double uv[2];
  ASSERT_TRUE(PinholeModel::Project(params, point, uv));
  EXPECT_DOUBLE_EQ(uv[0], 445.0);  // 500 * 1/4 + 320
  EXPECT_DOUBLE_EQ(uv[1], 440.0);  // 400 * 2/4 + 240
}

TEST(CameraModels, RadialTangentialNominal) {
  const double params[] = {400.0, 410.0, 320.0, 240.0, -0.3, 0.1, 0.001, -0.002};
  // x = 0.2, y = -0.1, r^2 = 0.05, radial = 1 + 0.05 (-0.3 + 0.05 * 0.1) = 0.98525,
  // x_d = 0.2 * 0.98525 + 2 * 0.001 * 0.2 * -0.1 - 0.002 * (0.05 + 0.08) = 0.19675,
  // y_d = -0.1 * 0.98525 + 0.001 * (0.05 + 0.02) + 2 * -0.002 * 0.2 * -0.1 = -0.098375.
  const double point[] = {0.4, -0.2, 2.0};
  double uv[2];
  ASSERT_TRUE(RadialTangentialModel::Project(params, point, uv));
  EXPECT_NEAR(uv[0], 400.0 * 0.19675 + 320.0, 1e-10);
  EXPECT_NEAR(uv[1], 410.0 * -0.098375 + 240.0, 1e-10);
  double uv_analytic[2];
  ASSERT_TRUE(
      RadialTangentialModel::ProjectWithJacobian(params, point, uv_analytic, nullptr, nullptr));
  EXPECT_NEAR(uv_analytic[0], uv[0], 1e-12);
  EXPECT_NEAR(uv_analytic[1], uv[1], 1e-12);
}

TEST(CameraModels, EquidistantNominal) {
  const double params[] = {300.0, 310.0, 320.0, 240.0, 0.01, -0.002, 0.0005, -0.0001};
  const auto theta_d = [&](double t) {
    const double t2 = t * t;
    return t *
           (1.0 + 0.01 * t2 - 0.002 * t2 * t2 + 0.0005 * t2 * t2 * t2 - 0.0001 * t2 * t2 * t2 * t2);
  };
  double uv[2];
  // (3, 4, 5): r = 5, theta = pi/4, direction (0.6, 0.8).
  const double p1[] = {3.0, 4.0, 5.0};
  ASSERT_TRUE(EquidistantModel::Project(params, p1, uv));
  EXPECT_NEAR(uv[0], 300.0 * theta_d(kPi / 4) * 0.6 + 320.0, 1e-10);
  EXPECT_NEAR(uv[1], 310.0 * theta_d(kPi / 4) * 0.8 + 240.0, 1e-10);
  // (0, 2, 0): theta = pi/2, straight down the image.
  const double p2[] = {0.0, 2.0, 0.0};
  ASSERT_TRUE(EquidistantModel::Project(params, p2, uv));
  EXPECT_NEAR(uv[0], 320.0, 1e-12);
  EXPECT_NEAR(uv[1], 310.0 * theta_d(kPi / 2) + 240.0, 1e-10);
  // (-1, 0, -1/sqrt(3)): theta = 2 pi / 3, behind the camera plane, still valid.
  const double p3[] = {-1.0, 0.0, -1.0 / std::sqrt(3.0)};
  ASSERT_TRUE(EquidistantModel::Project(params, p3, uv));
  EXPECT_NEAR(uv[0], -300.0 * theta_d(2 * kPi / 3) + 320.0, 1e-10);
  EXPECT_NEAR(uv[1], 240.0, 1e-12);
  // On the axis: the principal point.
  const double p4[] = {0.0, 0.0, 3.0};
  ASSERT_TRUE(EquidistantModel::Project(params, p4, uv));
  EXPECT_DOUBLE_EQ(uv[0], 320.0);
  EXPECT_DOUBLE_EQ(uv[1], 240.0);
}

// ---- Domains
// -------------------------------------------------------------------------------------

// Expects Project (double and Jet) and ProjectWithJacobian to agree on validity.
template <typename Model>
bool IsValid(const std::vector<double>& params, const Eigen::Vector3d& point) {
  double uv[2];
  const bool analytic =
      Model::ProjectWithJacobian(params.data(), point.data(), uv, nullptr, nullptr);
  const bool templated = Model::Project(params.data(), point.data(), uv);
  using Jet = ceres::Jet<double, 3>;
  const Jet point_jet[3] = {Jet(point.x(), 0), Jet(point.y(), 1), Jet(point.z(), 2)};
  std::vector<Jet> params_jet(params.begin(), params.end());
  Jet uv_jet[2];
  const bool jet = Model::Project(params_jet.data(), point_jet, uv_jet);
  EXPECT_EQ(analytic, templated) << point.transpose();
  EXPECT_EQ(analytic, jet) << point.transpose();
  return analytic;
}

TYPED_TEST(CameraModelTest, PointsOnOrBehindTheCameraPlane) {
  using Model = TypeParam;
  const std::vector<double> params = Realistic<Model>::Params();
  EXPECT_FALSE(IsValid<Model>(params, {0.0, 0.0, 0.0}));
  EXPECT_FALSE(IsValid<Model>(params, {0.0, 0.0, -1.0}));
  EXPECT_FALSE(IsValid<Model>(params, {0.0, 0.0, 0.5 * kMinDepth}));
  EXPECT_TRUE(IsValid<Model>(params, {0.0, 0.0, 2.0 * kMinDepth}));
  if constexpr (Model::kType == CameraModelType::kEquidistant) {
    // Valid up to theta = 3 pi / 4, beyond the camera plane.
    EXPECT_TRUE(IsValid<Model>(params, {1.0, 0.0, 0.0}));
    EXPECT_TRUE(IsValid<Model>(params, {0.3, 0.4, -0.2}));
    EXPECT_TRUE(IsValid<Model>(params, {std::sin(2.35), 0.0, std::cos(2.35)}));
    EXPECT_FALSE(IsValid<Model>(params, {std::sin(2.36), 0.0, std::cos(2.36)}));
    EXPECT_FALSE(IsValid<Model>(params, {1e-3, 0.0, -1.0}));
  } else {
    EXPECT_FALSE(IsValid<Model>(params, {1.0, 0.0, 0.0}));
    EXPECT_FALSE(IsValid<Model>(params, {0.3, 0.4, -0.2}));
  }
}

TYPED_TEST(CameraModelTest, UnprojectRejectsNonFinitePixels) {
  using Model = TypeParam;
  const std::vector<double> params = Realistic<Model>::Params();
  const double nan_uv[] = {std::nan(""), 100.0};
  const double inf_uv[] = {100.0, HUGE_VAL};
  double bearing[3];
  EXPECT_FALSE(Model::Unproject(params.data(), nan_uv, bearing));
  EXPECT_FALSE(Model::Unproject(params.data(), inf_uv, bearing));
}

TEST(CameraModels, RadialTangentialDomainEndsWhereTheRadialDistortionTurns) {
  // k1 = -0.5, k2 = 0: r (1 - 0.5 r^2) peaks at r^2 = 2/3.
  std::vector<double> params = {400.0, 400.0, 320.0, 240.0, -0.5, 0.0, 0.0, 0.0};
  EXPECT_NEAR(internal::RadialTangentialMaxRadiusSquared(-0.5, 0.0), 2.0 / 3.0, 1e-15);
  EXPECT_TRUE(IsValid<RadialTangentialModel>(params, {0.81, 0.0, 1.0}));   // r^2 = 0.656
  EXPECT_FALSE(IsValid<RadialTangentialModel>(params, {0.0, 0.82, 1.0}));  // r^2 = 0.672
  // k1 = -0.6, k2 = 0.1: 1 - 1.8 s + 0.5 s^2 has its first root at s = 1.8 - sqrt(1.24).
  const double s_max = 1.8 - std::sqrt(1.24);
  EXPECT_NEAR(internal::RadialTangentialMaxRadiusSquared(-0.6, 0.1), s_max, 1e-14);
  params[4] = -0.6;
  params[5] = 0.1;
  EXPECT_TRUE(IsValid<RadialTangentialModel>(params, {std::sqrt(0.99 * s_max), 0.0, 1.0}));
  EXPECT_FALSE(IsValid<RadialTangentialModel>(params, {std::sqrt(1.01 * s_max), 0.0, 1.0}));
  // Monotonic everywhere: no bound (EuRoC, k2 < 0 has one).
  EXPECT_TRUE(std::isinf(internal::RadialTangentialMaxRadiusSquared(-0.28340811, 0.07395907)));
  EXPECT_TRUE(std::isinf(internal::RadialTangentialMaxRadiusSquared(0.1, 0.0)));
  EXPECT_NEAR(internal::RadialTangentialMaxRadiusSquared(0.0, -0.2), 1.0, 1e-15);
  // A pixel beyond the largest distorted radius, 0.8165 * (1 - 1/3) = 0.544, does not unproject.
  params = {400.0, 400.0, 320.0, 240.0, -0.5, 0.0, 0.0, 0.0};
  const double inside[] = {320.0 + 400.0 * 0.5, 240.0};
  const double outside[] = {320.0 + 400.0 * 0.6, 240.0};
  double bearing[3];
  EXPECT_TRUE(RadialTangentialModel::Unproject(params.data(), inside, bearing));
  EXPECT_FALSE(RadialTangentialModel::Unproject(params.data(), outside, bearing));
}

TEST(CameraModels, EquidistantDomainEndsWhereTheDistortionTurns) {
  // k1 = -0.3: d theta_d / d theta = 1 - 0.9 theta^2 vanishes at theta = 1.0541.
  std::vector<double> params = {300.0, 300.0, 320.0, 240.0, -0.3, 0.0, 0.0, 0.0};
  const auto at = [](double theta) {
    return Eigen::Vector3d(std::sin(theta), 0.0, std::cos(theta));
  };
  EXPECT_TRUE(IsValid<EquidistantModel>(params, at(1.05)));
  EXPECT_FALSE(IsValid<EquidistantModel>(params, at(1.06)));
  // k1 = -0.5, k2 = 0.1: 1 - 1.5 s + 0.5 s^2 < 0 for s in (1, 2) and positive again beyond, where
  // theta_d increases locally but is no longer injective: theta = 1.6 must be rejected too.
  params[4] = -0.5;
  params[5] = 0.1;
  EXPECT_TRUE(IsValid<EquidistantModel>(params, at(0.99)));
  EXPECT_FALSE(IsValid<EquidistantModel>(params, at(1.2)));
  EXPECT_FALSE(IsValid<EquidistantModel>(params, at(1.6)));
  // A tangent touch: 1 - 2 s + s^2 = (1 - s)^2 (k1 = -2/3, k2 = 0.2) is zero at s = 1 only.
  params[4] = -2.0 / 3.0;
  params[5] = 0.2;
  EXPECT_TRUE(IsValid<EquidistantModel>(params, at(0.99)));
  EXPECT_FALSE(IsValid<EquidistantModel>(params, at(1.01)));
  // Beyond the largest distorted angle theta_d(1.0541) = 0.7027 nothing unprojects (k1 = -0.3).
  params = {300.0, 300.0, 320.0, 240.0, -0.3, 0.0, 0.0, 0.0};
  const double inside[] = {320.0 + 300.0 * 0.65, 240.0};
  const double outside[] = {320.0 + 300.0 * 0.75, 240.0};
  double bearing[3];
  EXPECT_TRUE(EquidistantModel::Unproject(params.data(), inside, bearing));
  EXPECT_FALSE(EquidistantModel::Unproject(params.data(), outside, bearing));
  // TUM-VI is monotonic over the whole capped range.
  EXPECT_TRUE(EquidistantModel::IsValidTheta(
      kTumViEquidistant.data(), EquidistantModel::kMaxTheta * EquidistantModel::kMaxTheta));
}

TEST(CameraModels, BernsteinPositivity) {
  // p(u) = (u - 0.5)^2 + eps in the Bernstein basis of degree 4: b_i = sum over the power basis.
  const auto bernstein = [](double c0, double c1, double c2) {
    // Degree-2 polynomial c0 + c1 u + c2 u^2 elevated to degree 4.
    return std::vector<double>{c0, c0 + c1 / 4, c0 + c1 / 2 + c2 / 6, c0 + 0.75 * c1 + c2 / 2,
                               c0 + c1 + c2};
  };
  EXPECT_TRUE(internal::BernsteinPositive(bernstein(0.25 + 1e-3, -1.0, 1.0).data(), 24));
  EXPECT_FALSE(internal::BernsteinPositive(bernstein(0.25 - 1e-3, -1.0, 1.0).data(), 24));
  EXPECT_FALSE(internal::BernsteinPositive(bernstein(1.0, -2.0, 0.0).data(), 24));  // p(1) < 0
}

// ---- Round trips
// ---------------------------------------------------------------------------------

// Every pixel of a 2-pixel grid over the whole image (edges included) unprojects, and projects
// back within 1e-6 px; bearings are unit vectors.
TYPED_TEST(CameraModelTest, UnprojectProjectRoundTripOverTheImage) {
  using Model = TypeParam;
  const std::vector<double> params = Realistic<Model>::Params();
  const int width = Realistic<Model>::kWidth;
  const int height = Realistic<Model>::kHeight;
  int count = 0;
  double max_error = 0.0;
  for (double v = -0.5; v <= height - 0.5; v += 2.0) {
    for (double u = -0.5; u <= width - 0.5; u += 2.0) {
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d bearing;
      ASSERT_TRUE(Model::Unproject(params.data(), uv.data(), bearing.data())) << uv.transpose();
      EXPECT_NEAR(bearing.norm(), 1.0, 1e-12);
      Eigen::Vector2d reprojected;
      ASSERT_TRUE(Model::ProjectWithJacobian(params.data(), bearing.data(), reprojected.data(),
                                             nullptr, nullptr))
          << uv.transpose();
      max_error = std::max(max_error, (reprojected - uv).norm());
      ++count;
    }
  }
  EXPECT_GT(count, 50000);
  EXPECT_LE(max_error, 1e-6) << "over " << count << " pixels";
}

TYPED_TEST(CameraModelTest, ProjectUnprojectRoundTripOverTheDomain) {
  using Model = TypeParam;
  const std::vector<double> params = Realistic<Model>::Params();
  for (const Eigen::Vector3d& point : TestPoints<Model>(11, 2000)) {
    SCOPED_TRACE(::testing::Message() << "seed 11, point " << point.transpose());
    Eigen::Vector2d uv;
    ASSERT_TRUE(
        Model::ProjectWithJacobian(params.data(), point.data(), uv.data(), nullptr, nullptr));
    Eigen::Vector3d bearing;
    ASSERT_TRUE(Model::Unproject(params.data(), uv.data(), bearing.data()));
    EXPECT_LE((bearing - point.normalized()).norm(), 1e-9);
  }
}

// ---- Jacobians
// -----------------------------------------------------------------------------------

TYPED_TEST(CameraModelTest, AnalyticJacobiansMatchCentralDifferences) {
  using Model = TypeParam;
  constexpr int kNumParams = Model::kNumParams;
  const std::vector<double> params = Realistic<Model>::Params();
  for (const Eigen::Vector3d& point : TestPoints<Model>(21, 200)) {
    SCOPED_TRACE(::testing::Message() << "seed 21, point " << point.transpose());
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
    Eigen::Matrix<double, 2, kNumParams, Eigen::RowMajor> J_params;
    ASSERT_TRUE(ProjectAnalytic<Model>(params, point, &uv, &J_point, &J_params));
    // Central differences, step 1e-6 relative.
    Eigen::Matrix<double, 2, 3> num_point;
    for (int i = 0; i < 3; ++i) {
      const double h = 1e-6 * std::max(1.0, std::abs(point[i]));
      Eigen::Vector3d plus = point, minus = point;
      plus[i] += h;
      minus[i] -= h;
      Eigen::Vector2d uv_plus, uv_minus;
      ASSERT_TRUE(ProjectAnalytic<Model>(params, plus, &uv_plus, nullptr, nullptr));
      ASSERT_TRUE(ProjectAnalytic<Model>(params, minus, &uv_minus, nullptr, nullptr));
      num_point.col(i) = (uv_plus - uv_minus) / (2 * h);
    }
    Eigen::Matrix<double, 2, kNumParams> num_params;
    for (int i = 0; i < kNumParams; ++i) {
      const double h = 1e-6 * std::max(1.0, std::abs(params[i]));
      std::vector<double> plus = params, minus = params;
      plus[i] += h;
      minus[i] -= h;
      Eigen::Vector2d uv_plus, uv_minus;
      ASSERT_TRUE(ProjectAnalytic<Model>(plus, point, &uv_plus, nullptr, nullptr));
      ASSERT_TRUE(ProjectAnalytic<Model>(minus, point, &uv_minus, nullptr, nullptr));
      num_params.col(i) = (uv_plus - uv_minus) / (2 * h);
    }
    // Entry-wise: 2e-6 relative plus 1e-6 absolute (the central-difference rounding noise is
    // about 1e-16 * |uv| / h = 5e-8 px per unit).
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(J_point(r, c), num_point(r, c), 2e-6 * std::abs(num_point(r, c)) + 1e-6)
            << "d_uv_d_point(" << r << ", " << c << ")";
      }
      for (int c = 0; c < kNumParams; ++c) {
        EXPECT_NEAR(J_params(r, c), num_params(r, c), 2e-6 * std::abs(num_params(r, c)) + 1e-6)
            << "d_uv_d_params(" << r << ", " << c << ")";
      }
    }
  }
}

TYPED_TEST(CameraModelTest, JetProjectMatchesProjectWithJacobian) {
  using Model = TypeParam;
  constexpr int kNumParams = Model::kNumParams;
  using Jet = ceres::Jet<double, 3 + kNumParams>;
  const std::vector<double> params = Realistic<Model>::Params();
  for (const Eigen::Vector3d& point : TestPoints<Model>(31, 200)) {
    SCOPED_TRACE(::testing::Message() << "seed 31, point " << point.transpose());
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
    Eigen::Matrix<double, 2, kNumParams, Eigen::RowMajor> J_params;
    ASSERT_TRUE(ProjectAnalytic<Model>(params, point, &uv, &J_point, &J_params));
    Jet point_jet[3];
    Jet params_jet[kNumParams];
    for (int i = 0; i < 3; ++i) point_jet[i] = Jet(point[i], i);
    for (int i = 0; i < kNumParams; ++i) params_jet[i] = Jet(params[i], 3 + i);
    Jet uv_jet[2];
    ASSERT_TRUE(Model::Project(params_jet, point_jet, uv_jet));
    // Entry-wise: 1e-9 relative to the entry plus 1e-11 of the largest one, so that a small entry
    // (e.g. d u / d Z near the axis) cannot hide behind the large ones.
    for (int r = 0; r < 2; ++r) {
      EXPECT_NEAR(uv_jet[r].a, uv[r], 1e-9);
      ASSERT_TRUE(uv_jet[r].v.allFinite());
      Eigen::Matrix<double, 3 + kNumParams, 1> analytic;
      analytic << J_point.row(r).transpose(), J_params.row(r).transpose();
      const double scale = analytic.cwiseAbs().maxCoeff();
      for (int c = 0; c < 3 + kNumParams; ++c) {
        EXPECT_NEAR(uv_jet[r].v[c], analytic[c], 1e-9 * std::abs(analytic[c]) + 1e-11 * scale)
            << "row " << r << " column " << c;
      }
    }
  }
}

TYPED_TEST(CameraModelTest, JacobianOnTheOpticalAxis) {
  using Model = TypeParam;
  const std::vector<double> params = Realistic<Model>::Params();
  // At (0, 0, Z) every model is the pinhole to first order: d uv / d point = [fx/Z 0 0; 0 fy/Z 0].
  const Eigen::Vector3d point(0.0, 0.0, 2.0);
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
  ASSERT_TRUE(ProjectAnalytic<Model>(params, point, &uv, &J_point, nullptr));
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> expected;
  expected << params[0] / 2.0, 0.0, 0.0, 0.0, params[1] / 2.0, 0.0;
  EXPECT_LE((J_point - expected).cwiseAbs().maxCoeff(), 1e-12) << J_point;
  EXPECT_NEAR(uv.x(), params[2], 1e-12);
  EXPECT_NEAR(uv.y(), params[3], 1e-12);
  using Jet = ceres::Jet<double, 3>;
  const Jet point_jet[3] = {Jet(0.0, 0), Jet(0.0, 1), Jet(2.0, 2)};
  std::vector<Jet> params_jet(params.begin(), params.end());
  Jet uv_jet[2];
  ASSERT_TRUE(Model::Project(params_jet.data(), point_jet, uv_jet));
  EXPECT_LE((uv_jet[0].v.transpose() - expected.row(0)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((uv_jet[1].v.transpose() - expected.row(1)).cwiseAbs().maxCoeff(), 1e-12);
}

// ---- Parameter checks
// ----------------------------------------------------------------------------

TYPED_TEST(CameraModelTest, CheckParams) {
  using Model = TypeParam;
  std::vector<double> params = Realistic<Model>::Params();
  EXPECT_EQ(Model::CheckParams(params.data()), "");
  params[0] = -3.0;
  EXPECT_EQ(Model::CheckParams(params.data()), "fx must be positive and finite, got -3");
  params = Realistic<Model>::Params();
  params[1] = 0.0;
  EXPECT_EQ(Model::CheckParams(params.data()), "fy must be positive and finite, got 0");
  params = Realistic<Model>::Params();
  params[3] = std::nan("");
  EXPECT_EQ(Model::CheckParams(params.data()), "cy must be finite, got nan");
  if constexpr (Model::kNumParams > 4) {
    params = Realistic<Model>::Params();
    params[4] = HUGE_VAL;
    EXPECT_EQ(Model::CheckParams(params.data()), "k1 must be finite, got inf");
  }
}

}  // namespace
}  // namespace cairn::factors
