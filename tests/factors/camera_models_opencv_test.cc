// The Brown-Conrady models (radtan, radtan5, rational) against OpenCV, whose distCoeffs vector is
// their coefficient layout: cv::projectPoints (pixels and its Jacobians with respect to the
// point, fx fy cx cy and the coefficients) and cv::undistortPoints (normalised coordinates), on
// random pixels over each image. OpenCV is a test-only dependency of cairn::factors.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "cairn/factors/camera_models.h"

namespace cairn::factors {
namespace {

struct TestCamera {
  std::string name;
  std::vector<double> params;
  int width;
  int height;
};

// EuRoC cam0, TUM RGB-D fr1 and fr2 (5 coefficients), and rational lenses: a moderate one and a
// 150-degree wide-angle one (corners 1.6 normalised units from the centre, 4.6 undistorted).
template <typename Model>
std::vector<TestCamera> Cameras() {
  if constexpr (Model::kType == CameraModelType::kRadialTangential) {
    return {
        {"euroc",
         {458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05},
         752,
         480}};
  } else if constexpr (Model::kType == CameraModelType::kRadialTangentialK3) {
    return {{"tum_fr1",
             {517.3, 516.5, 318.6, 255.3, 0.2624, -0.9531, -0.0054, 0.0026, 1.1633},
             640,
             480},
            {"tum_fr2",
             {520.9, 521.0, 325.1, 249.7, 0.2312, -0.7849, -0.0033, -0.0001, 0.9172},
             640,
             480}};
  } else {
    return {{"moderate",
             {600.0, 601.0, 320.5, 240.5, -0.25, 0.08, 0.0012, -0.0008, 0.01, 0.05, 0.01, 0.002},
             640,
             480},
            {"wide",
             {450.0, 452.0, 639.5, 399.5, 0.1, 0.002, 0.0004, -0.0003, 1e-4, 0.6, 0.01, 5e-4},
             1280,
             800}};
  }
}

cv::Mat CameraMatrix(const std::vector<double>& p) {
  return (cv::Mat_<double>(3, 3) << p[0], 0.0, p[2], 0.0, p[1], p[3], 0.0, 0.0, 1.0);
}

cv::Mat DistCoeffs(const std::vector<double>& p) {
  return cv::Mat(std::vector<double>(p.begin() + 4, p.end()), true);
}

// Random pixels over the image, with their bearings from Model::Unproject scaled to depths in
// [0.5, 8] m.
template <typename Model>
void RandomPoints(const TestCamera& camera, unsigned seed, int count,
                  std::vector<cv::Point2d>* pixels, std::vector<cv::Point3d>* points) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, camera.width - 0.5);
  std::uniform_real_distribution<double> v(-0.5, camera.height - 0.5);
  std::uniform_real_distribution<double> depth(0.5, 8.0);
  for (int i = 0; i < count; ++i) {
    const double uv[2] = {u(rng), v(rng)};
    Eigen::Vector3d bearing;
    ASSERT_TRUE(Model::Unproject(camera.params.data(), uv, bearing.data()))
        << camera.name << ", seed " << seed << ", pixel " << uv[0] << " " << uv[1];
    const Eigen::Vector3d point = depth(rng) * bearing;
    pixels->emplace_back(uv[0], uv[1]);
    points->emplace_back(point.x(), point.y(), point.z());
  }
}

template <typename Model>
class CameraModelOpenCvTest : public ::testing::Test {};
using Models = ::testing::Types<RadialTangentialModel, RadialTangentialK3Model, RationalModel>;
TYPED_TEST_SUITE(CameraModelOpenCvTest, Models);

// Pixels to 1e-9 px; Jacobians (cv::projectPoints with rvec = tvec = 0: d/dtvec is d/dpoint, then
// fx, fy, cx, cy and the distortion coefficients in the model's order) to 1e-9 relative.
TYPED_TEST(CameraModelOpenCvTest, ProjectAgreesWithCvProjectPoints) {
  using Model = TypeParam;
  constexpr int kNumParams = Model::kNumParams;
  for (const TestCamera& camera : Cameras<Model>()) {
    SCOPED_TRACE(camera.name + ", seed 41");
    std::vector<cv::Point2d> pixels;
    std::vector<cv::Point3d> points;
    RandomPoints<Model>(camera, 41, 500, &pixels, &points);
    std::vector<cv::Point2d> projected;
    cv::Mat jacobian;
    cv::projectPoints(points, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F),
                      CameraMatrix(camera.params), DistCoeffs(camera.params), projected, jacobian);
    ASSERT_EQ(jacobian.cols, 10 + kNumParams - 4);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d point(points[i].x, points[i].y, points[i].z);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
      Eigen::Matrix<double, 2, kNumParams, Eigen::RowMajor> J_params;
      ASSERT_TRUE(Model::ProjectWithJacobian(camera.params.data(), point.data(), uv.data(),
                                             J_point.data(), J_params.data()));
      EXPECT_NEAR(uv.x(), projected[i].x, 1e-9) << "point " << i;
      EXPECT_NEAR(uv.y(), projected[i].y, 1e-9) << "point " << i;
      EXPECT_NEAR(uv.x(), pixels[i].x, 1e-6) << "point " << i;  // the pixel it came from
      EXPECT_NEAR(uv.y(), pixels[i].y, 1e-6) << "point " << i;
      for (int r = 0; r < 2; ++r) {
        const double* cv_row = jacobian.ptr<double>(2 * static_cast<int>(i) + r);
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(J_point(r, c), cv_row[3 + c], 1e-9 * (1.0 + std::abs(cv_row[3 + c])))
              << "d_uv_d_point(" << r << ", " << c << "), point " << i;
        }
        for (int c = 0; c < kNumParams; ++c) {
          EXPECT_NEAR(J_params(r, c), cv_row[6 + c], 1e-9 * (1.0 + std::abs(cv_row[6 + c])))
              << "d_uv_d_params(" << r << ", " << c << "), point " << i;
        }
      }
    }
  }
}

// Normalised coordinates to 1e-9 against cv::undistortPoints run to convergence (its fixed-point
// iteration, 1000 steps or 1e-11 px).
TYPED_TEST(CameraModelOpenCvTest, UnprojectAgreesWithCvUndistortPoints) {
  using Model = TypeParam;
  for (const TestCamera& camera : Cameras<Model>()) {
    SCOPED_TRACE(camera.name + ", seed 43");
    std::vector<cv::Point2d> pixels;
    std::vector<cv::Point3d> points;
    RandomPoints<Model>(camera, 43, 500, &pixels, &points);
    std::vector<cv::Point2d> normalised;
    cv::undistortPoints(
        pixels, normalised, CameraMatrix(camera.params), DistCoeffs(camera.params), cv::noArray(),
        cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 1000, 1e-11));
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector3d point(points[i].x, points[i].y, points[i].z);
      EXPECT_NEAR(point.x() / point.z(), normalised[i].x, 1e-9) << "pixel " << i;
      EXPECT_NEAR(point.y() / point.z(), normalised[i].y, 1e-9) << "pixel " << i;
    }
  }
}

}  // namespace
}  // namespace cairn::factors
