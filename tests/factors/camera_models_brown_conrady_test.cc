// The Brown-Conrady models beyond radtan: radtan5 (k3) and rational (k4..k6). Hand-computed
// projections, reduction to radtan when the extra coefficients are zero, domains (monotonicity
// and the rational denominator), the polynomial positivity test, and unprojection of strongly
// distorted cameras: it converges over their whole image and reports pixels without a preimage
// as failures instead of returning a wrong bearing. (The typed round-trip and Jacobian tests of
// every model are in camera_models_test.cc.)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "cairn/factors/camera_models.h"

namespace cairn::factors {
namespace {

// r radial(r^2) with the radial factor written out (no tangential terms), for the checks below.
double DistortedRadius(const std::vector<double>& p, double r) {
  const double s = r * r;
  const double k3 = p.size() > 8 ? p[8] : 0.0;
  double den = 1.0;
  if (p.size() == 12) den = 1.0 + p[9] * s + p[10] * s * s + p[11] * s * s * s;
  return r * (1.0 + p[4] * s + p[5] * s * s + k3 * s * s * s) / den;
}

// Project (double and Jet) and ProjectWithJacobian agree on validity; returns it.
template <typename Model>
bool IsValid(const std::vector<double>& params, const Eigen::Vector3d& point) {
  double uv[2];
  const bool analytic =
      Model::ProjectWithJacobian(params.data(), point.data(), uv, nullptr, nullptr);
  EXPECT_EQ(Model::Project(params.data(), point.data(), uv), analytic) << point.transpose();
  using Jet = ceres::Jet<double, 3>;
  const Jet point_jet[3] = {Jet(point.x(), 0), Jet(point.y(), 1), Jet(point.z(), 2)};
  const std::vector<Jet> params_jet(params.begin(), params.end());
  Jet uv_jet[2];
  EXPECT_EQ(Model::Project(params_jet.data(), point_jet, uv_jet), analytic) << point.transpose();
  return analytic;
}

// Statistics of unprojecting a grid of pixels over [u0, u1] x [v0, v1].
struct GridResult {
  int unprojected = 0;
  int failed = 0;
  double max_reprojection_error = 0.0;  // pixels, over the unprojected ones
};

template <typename Model>
GridResult UnprojectGrid(const std::vector<double>& p, double u0, double u1, double v0, double v1,
                         double step) {
  GridResult result;
  for (double v = v0; v <= v1; v += step) {
    for (double u = u0; u <= u1; u += step) {
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d bearing;
      if (!Model::Unproject(p.data(), uv.data(), bearing.data())) {
        ++result.failed;
        continue;
      }
      ++result.unprojected;
      Eigen::Vector2d back;
      const bool projects =
          Model::ProjectWithJacobian(p.data(), bearing.data(), back.data(), nullptr, nullptr);
      EXPECT_TRUE(projects) << "pixel " << uv.transpose() << " bearing " << bearing.transpose();
      EXPECT_NEAR(bearing.norm(), 1.0, 1e-12);
      const double error = projects ? (back - uv).norm() : HUGE_VAL;
      result.max_reprojection_error = std::max(result.max_reprojection_error, error);
    }
  }
  return result;
}

// ---- Nominal values by hand
// ----------------------------------------------------------------------

TEST(BrownConrady, RadialTangentialK3Nominal) {
  const double params[] = {400.0, 410.0, 320.0, 240.0, -0.3, 0.1, 0.001, -0.002, 0.05};
  // x = 0.2, y = -0.1, s = 0.05: radial = 1 + 0.05 (-0.3 + 0.05 (0.1 + 0.05 * 0.05)) = 0.98525625,
  // x_d = 0.2 radial + 2 * 0.001 * 0.2 * -0.1 - 0.002 (0.05 + 0.08) = 0.19675125,
  // y_d = -0.1 radial + 0.001 (0.05 + 0.02) + 2 * -0.002 * 0.2 * -0.1 = -0.098375625.
  const double point[] = {0.4, -0.2, 2.0};
  double uv[2];
  ASSERT_TRUE(RadialTangentialK3Model::Project(params, point, uv));
  EXPECT_NEAR(uv[0], 400.0 * 0.19675125 + 320.0, 1e-10);
  EXPECT_NEAR(uv[1], 410.0 * -0.098375625 + 240.0, 1e-10);
  double uv_analytic[2];
  ASSERT_TRUE(
      RadialTangentialK3Model::ProjectWithJacobian(params, point, uv_analytic, nullptr, nullptr));
  EXPECT_NEAR(uv_analytic[0], uv[0], 1e-12);
  EXPECT_NEAR(uv_analytic[1], uv[1], 1e-12);
}

TEST(BrownConrady, RationalNominal) {
  const double params[] = {400.0, 410.0,  320.0, 240.0, -0.3, 0.1,
                           0.001, -0.002, 0.05,  0.2,   -0.1, 0.02};
  // The same point: numerator 0.98525625 (above), denominator 1 + 0.05 (0.2 + 0.05 (-0.1 + 0.05 *
  // 0.02)) = 1.0097525, radial = 0.975740342311606, x_d = 0.194848068462321,
  // y_d = -0.0974240342311606.
  const double point[] = {0.4, -0.2, 2.0};
  double uv[2];
  ASSERT_TRUE(RationalModel::Project(params, point, uv));
  EXPECT_NEAR(uv[0], 400.0 * 0.194848068462321 + 320.0, 1e-9);
  EXPECT_NEAR(uv[1], 410.0 * -0.0974240342311606 + 240.0, 1e-9);
  double uv_analytic[2];
  ASSERT_TRUE(RationalModel::ProjectWithJacobian(params, point, uv_analytic, nullptr, nullptr));
  EXPECT_NEAR(uv_analytic[0], uv[0], 1e-12);
  EXPECT_NEAR(uv_analytic[1], uv[1], 1e-12);
}

// With k3 = 0 (and k4 = k5 = k6 = 0) both models are radtan: same pixels, Jacobians, bearings.
TEST(BrownConrady, ZeroExtraCoefficientsReduceToRadtan) {
  const std::vector<double> radtan = {458.654,     457.296,    367.215,    248.375,
                                      -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  std::vector<double> k3 = radtan;
  k3.push_back(0.0);
  std::vector<double> rational = k3;
  rational.insert(rational.end(), {0.0, 0.0, 0.0});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> normalised(-0.8, 0.8);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d point(normalised(rng), normalised(rng), 1.0);
    SCOPED_TRACE(::testing::Message() << "seed 5, point " << point.transpose());
    Eigen::Vector2d uv4, uv5, uv8;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J4, J5, J8;
    Eigen::Matrix<double, 2, 8, Eigen::RowMajor> P4;
    Eigen::Matrix<double, 2, 9, Eigen::RowMajor> P5;
    Eigen::Matrix<double, 2, 12, Eigen::RowMajor> P8;
    ASSERT_TRUE(RadialTangentialModel::ProjectWithJacobian(radtan.data(), point.data(), uv4.data(),
                                                           J4.data(), P4.data()));
    ASSERT_TRUE(RadialTangentialK3Model::ProjectWithJacobian(k3.data(), point.data(), uv5.data(),
                                                             J5.data(), P5.data()));
    ASSERT_TRUE(RationalModel::ProjectWithJacobian(rational.data(), point.data(), uv8.data(),
                                                   J8.data(), P8.data()));
    EXPECT_LE((uv5 - uv4).norm(), 1e-12);
    EXPECT_LE((uv8 - uv4).norm(), 1e-12);
    EXPECT_LE((J5 - J4).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE((J8 - J4).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE((P5.leftCols<8>() - P4).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE((P8.leftCols<8>() - P4).cwiseAbs().maxCoeff(), 1e-9);
    // d uv / d k3 = f x r^6 (both models), d uv / d k4 = -f y radial r^2 (rational, den = 1).
    const double r2 = point.x() * point.x() + point.y() * point.y();
    const double radial = 1.0 + radtan[4] * r2 + radtan[5] * r2 * r2;
    EXPECT_NEAR(P5(0, 8), radtan[0] * point.x() * r2 * r2 * r2, 1e-9);
    EXPECT_NEAR(P8(1, 9), -radtan[1] * point.y() * radial * r2, 1e-9);
    Eigen::Vector3d b4, b5, b8;
    ASSERT_TRUE(RadialTangentialModel::Unproject(radtan.data(), uv4.data(), b4.data()));
    ASSERT_TRUE(RadialTangentialK3Model::Unproject(k3.data(), uv4.data(), b5.data()));
    ASSERT_TRUE(RationalModel::Unproject(rational.data(), uv4.data(), b8.data()));
    EXPECT_LE((b5 - b4).norm(), 1e-12);
    EXPECT_LE((b8 - b4).norm(), 1e-12);
    EXPECT_LE((b4 - point.normalized()).norm(), 1e-10);
  }
}

// Why TUM fr1 needs k3: with it dropped (the 4-coefficient radtan Cairn used before), the
// bearing of a pixel projects back elsewhere, by several pixels on average and tens of pixels in
// the corners, where radtan's domain (k2 < 0) even ends before the image does.
TEST(BrownConrady, TumFr1WithoutK3IsFarOff) {
  const std::vector<double> fr1 = {517.3,   516.5,   318.6,  255.3, 0.2624,
                                   -0.9531, -0.0054, 0.0026, 1.1633};
  const std::vector<double> dropped(fr1.begin(), fr1.begin() + 8);
  double sum = 0.0;
  double max_shift = 0.0;
  int count = 0;
  int outside = 0;
  for (double v = -0.5; v <= 479.5; v += 2.0) {
    for (double u = -0.5; u <= 639.5; u += 2.0) {
      const double uv[2] = {u, v};
      Eigen::Vector3d bearing;
      ASSERT_TRUE(RadialTangentialK3Model::Unproject(fr1.data(), uv, bearing.data()));
      Eigen::Vector2d back;
      if (!RadialTangentialModel::ProjectWithJacobian(dropped.data(), bearing.data(), back.data(),
                                                      nullptr, nullptr)) {
        ++outside;
        continue;
      }
      const double shift = (back - Eigen::Vector2d(u, v)).norm();
      sum += shift;
      max_shift = std::max(max_shift, shift);
      ++count;
    }
  }
  std::printf("fr1 without k3: mean shift %.2f px, max %.2f px, %d pixels outside its domain\n",
              sum / count, max_shift, outside);
  EXPECT_GT(sum / count, 5.0);
  EXPECT_GT(max_shift, 60.0);
  EXPECT_GT(outside, 0);
}

// ---- Domains
// -------------------------------------------------------------------------------------

TEST(BrownConrady, RadialTangentialK3DomainEndsWhereTheDistortionTurns) {
  // k3 = -1/7: d(r radial)/dr = 1 - s^3 vanishes at s = 1.
  std::vector<double> params = {400.0, 400.0, 320.0, 240.0, 0.0, 0.0, 0.0, 0.0, -1.0 / 7.0};
  EXPECT_TRUE(IsValid<RadialTangentialK3Model>(params, {std::sqrt(0.99), 0.0, 1.0}));
  EXPECT_FALSE(IsValid<RadialTangentialK3Model>(params, {0.0, std::sqrt(1.01), 1.0}));
  EXPECT_FALSE(IsValid<RadialTangentialK3Model>(params, {3.0, 0.0, 1.0}));
  // TUM fr1 and fr2 (k3 > 0) are monotonic for every radius.
  const std::vector<double> fr1 = {517.3,   516.5,   318.6,  255.3, 0.2624,
                                   -0.9531, -0.0054, 0.0026, 1.1633};
  const std::vector<double> fr2 = {520.9,   521.0,   325.1,   249.7, 0.2312,
                                   -0.7849, -0.0033, -0.0001, 0.9172};
  EXPECT_TRUE(RadialTangentialK3Model::IsValidRadius(fr1.data(), 1e4));
  EXPECT_TRUE(RadialTangentialK3Model::IsValidRadius(fr2.data(), 1e4));
  // A k3 = 0 radtan5 has radtan's closed-form domain: k1 = -0.5 peaks at s = 2/3.
  params = {400.0, 400.0, 320.0, 240.0, -0.5, 0.0, 0.0, 0.0, 0.0};
  EXPECT_TRUE(RadialTangentialK3Model::IsValidRadius(params.data(), 0.999 * 2.0 / 3.0));
  EXPECT_FALSE(RadialTangentialK3Model::IsValidRadius(params.data(), 1.001 * 2.0 / 3.0));
}

TEST(BrownConrady, RationalDomainEndsAtTheTurnOrThePole) {
  // k4 = 0.5: r / (1 + s / 2) has d/dr = (1 - s / 2) / den^2: it turns at s = 2.
  std::vector<double> params = {400.0, 400.0, 320.0, 240.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0};
  EXPECT_TRUE(IsValid<RationalModel>(params, {std::sqrt(1.98), 0.0, 1.0}));
  EXPECT_FALSE(IsValid<RationalModel>(params, {std::sqrt(2.02), 0.0, 1.0}));
  // k4 = -0.5: r / (1 - s / 2) increases everywhere (d/dr = (1 + s / 2) / den^2 > 0) but has a
  // pole at s = 2, where the domain ends.
  params[9] = -0.5;
  EXPECT_TRUE(IsValid<RationalModel>(params, {0.0, std::sqrt(1.98), 1.0}));
  EXPECT_FALSE(IsValid<RationalModel>(params, {0.0, std::sqrt(2.02), 1.0}));
  EXPECT_FALSE(IsValid<RationalModel>(params, {0.0, 5.0, 1.0}));
  // Pixels beyond the pole's image are still reached (r_d -> infinity there).
  const double far[] = {320.0 + 400.0 * 50.0, 240.0};
  Eigen::Vector3d bearing;
  ASSERT_TRUE(RationalModel::Unproject(params.data(), far, bearing.data()));
  EXPECT_LT(bearing.x() * bearing.x() / (bearing.z() * bearing.z()), 2.0);
}

TEST(BrownConrady, PolynomialPositivity) {
  // (s - 1)^2 +- 1e-3.
  const double above[] = {1.001, -2.0, 1.0};
  const double below[] = {0.999, -2.0, 1.0};
  EXPECT_TRUE(internal::PolynomialPositiveUpTo(above, 2, 3.0));
  EXPECT_FALSE(internal::PolynomialPositiveUpTo(below, 2, 3.0));
  EXPECT_TRUE(internal::PolynomialPositiveUpTo(below, 2, 0.9));
  // (1 - s)^6 +- 1e-4, degree 6: below is negative for |1 - s| < 0.2154.
  const double sixth_above[] = {1.0001, -6.0, 15.0, -20.0, 15.0, -6.0, 1.0};
  const double sixth_below[] = {0.9999, -6.0, 15.0, -20.0, 15.0, -6.0, 1.0};
  EXPECT_TRUE(internal::PolynomialPositiveUpTo(sixth_above, 6, 2.5));
  EXPECT_FALSE(internal::PolynomialPositiveUpTo(sixth_below, 6, 2.5));
  EXPECT_TRUE(internal::PolynomialPositiveUpTo(sixth_below, 6, 0.78));
  EXPECT_FALSE(internal::PolynomialPositiveUpTo(sixth_below, 6, 0.79));
  // Negative at the end point only.
  const double line[] = {1.0, -1.0};
  EXPECT_TRUE(internal::PolynomialPositiveUpTo(line, 1, 0.999));
  EXPECT_FALSE(internal::PolynomialPositiveUpTo(line, 1, 1.0));
}

// ---- Unprojection of strongly distorted cameras
// ---------------------------------------------------

// The radial stage inverts r radial(r^2) to rounding over the whole range of a wide rational lens.
TEST(BrownConrady, UndistortRadiusInvertsTheRadialDistortion) {
  const std::vector<double> wide = {380.0, 380.0, 639.5, 399.5, 0.1,  0.002,
                                    0.0,   0.0,   1e-4,  0.6,   0.01, 5e-4};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> radius(0.0, 12.0);
  for (int i = 0; i < 2000; ++i) {
    const double r = radius(rng);
    EXPECT_NEAR(RationalModel::UndistortRadius(wide.data(), DistortedRadius(wide, r)), r,
                1e-9 * (1.0 + r * r))
        << "seed 3, r " << r;
  }
}

// Every pixel of strongly distorted cameras unprojects, and projects back within 1e-6 px: a
// 168-degree rational lens (corners 84 degrees off the axis, r = 10 for r_d = 2) and a radtan5
// lens whose corners lie within 6 % of the fold of its radial distortion.
TEST(BrownConrady, UnprojectConvergesOverStronglyDistortedImages) {
  // (With tangential terms ten times larger, p1 = 1.5e-3, they fold the 2x2 map near the top right
  // corner, 19 normalised units off axis, and 47 pixels there have no preimage.)
  const std::vector<double> wide = {380.0, 380.0, 639.5, 399.5, 0.1,  0.002,
                                    1e-4,  -5e-5, 1e-4,  0.6,   0.01, 5e-4};
  const GridResult rational = UnprojectGrid<RationalModel>(wide, -0.5, 1279.5, -0.5, 799.5, 2.0);
  EXPECT_EQ(rational.failed, 0);
  EXPECT_GT(rational.unprojected, 250000);
  EXPECT_LE(rational.max_reprojection_error, 1e-6);
  Eigen::Vector3d corner;
  const double corner_uv[] = {-0.5, -0.5};
  ASSERT_TRUE(RationalModel::Unproject(wide.data(), corner_uv, corner.data()));
  EXPECT_GT(std::acos(corner.z()), 1.4);  // more than 80 degrees off the axis

  const std::vector<double> fold = {500.0, 500.0, 375.5, 239.5, -0.35, 0.15, 1e-3, -5e-4, -0.03};
  const GridResult k3 = UnprojectGrid<RadialTangentialK3Model>(fold, -0.5, 751.5, -0.5, 479.5, 2.0);
  EXPECT_EQ(k3.failed, 0);
  EXPECT_GT(k3.unprojected, 90000);
  EXPECT_LE(k3.max_reprojection_error, 1e-6);
}

// A radtan5 lens whose radial distortion folds back inside the image (it peaks at r_d = 0.9456,
// the corners are at 1.06): every pixel inside the fold unprojects exactly, every pixel beyond it
// fails (it is the image of no point of the domain) and none returns a wrong bearing.
TEST(BrownConrady, UnprojectReportsPixelsBeyondTheFold) {
  const std::vector<double> params = {420.0, 420.0, 375.5, 239.5, -0.35, 0.15, 0.0, 0.0, -0.03};
  // The largest distorted radius, by a dense scan of r radial(r^2) up to where it turns.
  double r_d_max = 0.0;
  for (double r = 1e-4; r < 3.0; r += 1e-6) {
    const double r_d = DistortedRadius(params, r);
    if (r_d <= r_d_max) break;
    r_d_max = r_d;
  }
  EXPECT_NEAR(r_d_max, 0.9456, 1e-4);
  int inside = 0;
  int beyond = 0;
  for (double v = -0.5; v <= 479.5; v += 2.0) {
    for (double u = -0.5; u <= 751.5; u += 2.0) {
      const double r_d = std::hypot((u - params[2]) / params[0], (v - params[3]) / params[1]);
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d bearing;
      const bool ok = RadialTangentialK3Model::Unproject(params.data(), uv.data(), bearing.data());
      if (r_d < (1.0 - 1e-6) * r_d_max) {
        ++inside;
        ASSERT_TRUE(ok) << "pixel " << uv.transpose() << ", r_d " << r_d;
        Eigen::Vector2d back;
        ASSERT_TRUE(RadialTangentialK3Model::ProjectWithJacobian(params.data(), bearing.data(),
                                                                 back.data(), nullptr, nullptr));
        EXPECT_LE((back - uv).norm(), 1e-6) << "pixel " << uv.transpose();
      } else if (r_d > (1.0 + 1e-6) * r_d_max) {
        ++beyond;
        EXPECT_FALSE(ok) << "pixel " << uv.transpose() << ", r_d " << r_d;
      }
    }
  }
  EXPECT_GT(inside, 50000);
  EXPECT_GT(beyond, 1000);
}

// With strong tangential terms, over a grid three times the image in each direction: whatever
// Unproject accepts projects back onto its pixel (no wrong bearings), for both models.
TEST(BrownConrady, UnprojectNeverReturnsAWrongBearing) {
  const std::vector<double> k3 = {420.0, 420.0, 375.5, 239.5, -0.35, 0.15, 0.03, -0.02, -0.03};
  const GridResult a =
      UnprojectGrid<RadialTangentialK3Model>(k3, -752.0, 1504.0, -480.0, 960.0, 6.0);
  EXPECT_GT(a.unprojected, 10000);
  EXPECT_GT(a.failed, 10000);
  EXPECT_LE(a.max_reprojection_error, 1e-6);
  const std::vector<double> rational = {380.0, 380.0, 639.5, 399.5, -0.2, 0.02,
                                        0.02,  0.01,  0.0,   0.3,   0.0,  0.0};
  const GridResult b = UnprojectGrid<RationalModel>(rational, -1280.0, 2560.0, -800.0, 1600.0, 6.0);
  EXPECT_GT(b.unprojected, 3000);
  EXPECT_GT(b.failed, 0);
  EXPECT_LE(b.max_reprojection_error, 1e-6);
}

// The former radtan unprojection: plain Newton on the 2x2 distortion from (x_d, y_d), the same
// tolerance and domain test; true with the normalised point (x, y).
bool PlainNewtonUnproject(const std::vector<double>& p, const double* uv, double* xy) {
  const double tx = (uv[0] - p[2]) / p[0];
  const double ty = (uv[1] - p[3]) / p[1];
  double x = tx;
  double y = ty;
  for (int iteration = 0; iteration < RationalModel::kMaxIterations; ++iteration) {
    double xd, yd, D[4];
    RationalModel::Distort(p.data(), x, y, &xd, &yd, D);
    const double ex = xd - tx;
    const double ey = yd - ty;
    if (std::abs(ex) < RationalModel::kTolerance && std::abs(ey) < RationalModel::kTolerance) {
      xy[0] = x;
      xy[1] = y;
      return RationalModel::IsValidRadius(p.data(), x * x + y * y);
    }
    const double det = D[0] * D[3] - D[1] * D[2];
    if (!(std::abs(det) > 1e-12)) return false;
    x -= (D[3] * ex - D[1] * ey) / det;
    y -= (D[0] * ey - D[2] * ex) / det;
    if (!std::isfinite(x) || !std::isfinite(y)) return false;
  }
  return false;
}

// Random strongly distorted cameras (barrel or pincushion k1, k2, k3, tangential up to 2e-3, and
// for every second one a rational denominator), random pixels up to 2.3 normalised units from the
// centre: Unproject succeeds wherever plain Newton from the distorted point does, almost always
// at the same point, and on many pixels where it does not; whatever it accepts projects back.
TEST(BrownConrady, UnprojectConvergesWherePlainNewtonDoesAndBeyond) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int both = 0;
  int only_bracketed = 0;
  int only_plain = 0;
  int different = 0;
  for (int c = 0; c < 200; ++c) {
    std::vector<double> p = {300.0,        300.0,        0.0,           0.0,
                             0.6 * U(rng), 0.3 * U(rng), 2e-3 * U(rng), 2e-3 * U(rng),
                             0.1 * U(rng), 0.0,          0.0,           0.0};
    if (c % 2 == 1) {
      p[9] = 2.0 * std::abs(U(rng));
      p[10] = 0.5 * U(rng);
      p[11] = 0.05 * U(rng);
      p[4] += 0.7 * p[9];
    }
    for (int i = 0; i < 2000; ++i) {
      const double uv[2] = {700.0 * U(rng), 450.0 * U(rng)};
      SCOPED_TRACE(::testing::Message()
                   << "seed 17, camera " << c << ", pixel " << uv[0] << " " << uv[1]);
      Eigen::Vector3d bearing;
      double xy[2] = {0.0, 0.0};
      const bool bracketed = RationalModel::Unproject(p.data(), uv, bearing.data());
      const bool plain = PlainNewtonUnproject(p, uv, xy);
      if (bracketed) {
        Eigen::Vector2d back;
        ASSERT_TRUE(RationalModel::ProjectWithJacobian(p.data(), bearing.data(), back.data(),
                                                       nullptr, nullptr));
        EXPECT_LE((back - Eigen::Vector2d(uv[0], uv[1])).norm(), 1e-6);
      }
      if (bracketed && plain) {
        ++both;
        // Far off axis the tangential terms can fold the 2x2 map, and plain Newton may land on
        // another preimage (one was 437 normalised units out): count them.
        const double gap =
            std::hypot(bearing.x() / bearing.z() - xy[0], bearing.y() / bearing.z() - xy[1]);
        different += gap > 1e-9;
      }
      only_bracketed += bracketed && !plain;
      only_plain += plain && !bracketed;
    }
  }
  std::printf(
      "400000 pixels: both %d (different points %d), only bracketed %d, only plain Newton %d\n",
      both, different, only_bracketed, only_plain);
  EXPECT_EQ(only_plain, 0);
  EXPECT_LT(different, both / 1000);
  EXPECT_GT(only_bracketed, 1000);
  EXPECT_GT(both, 100000);
}

}  // namespace
}  // namespace cairn::factors
