// StereoRectifier on rigs of distorted cameras (radtan, radtan5, rational): OpenCV's
// stereoRectify / initUndistortRectifyMap receive each model's coefficients as distCoeffs, so a
// dot drawn where a 3D point projects through the distorted camera must land, after the remap,
// where the point projects through the rectified pinhole camera, in both images and on one row.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/stereo.h"

namespace cairn::frontend {
namespace {

using factors::CameraModelType;

// An 8-bit image with Gaussian dots (sigma 1.5 px, peak 250) at `centres`.
cv::Mat DrawDots(int width, int height, const std::vector<Eigen::Vector2d>& centres) {
  cv::Mat image(height, width, CV_8UC1, cv::Scalar(0));
  for (const Eigen::Vector2d& c : centres) {
    for (int v = static_cast<int>(c.y()) - 6; v <= static_cast<int>(c.y()) + 6; ++v) {
      for (int u = static_cast<int>(c.x()) - 6; u <= static_cast<int>(c.x()) + 6; ++u) {
        if (u < 0 || v < 0 || u >= width || v >= height) continue;
        const double d2 = (u - c.x()) * (u - c.x()) + (v - c.y()) * (v - c.y());
        const double value = image.at<uchar>(v, u) + 250.0 * std::exp(-d2 / (2.0 * 1.5 * 1.5));
        image.at<uchar>(v, u) = static_cast<uchar>(std::min(255.0, std::round(value)));
      }
    }
  }
  return image;
}

// Intensity centroid in the (2 * 5 + 1)^2 window around the pixel nearest to `guess`.
Eigen::Vector2d Centroid(const cv::Mat& image, const Eigen::Vector2d& guess) {
  const int u0 = static_cast<int>(std::lround(guess.x()));
  const int v0 = static_cast<int>(std::lround(guess.y()));
  double sum = 0.0;
  Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
  for (int v = v0 - 5; v <= v0 + 5; ++v) {
    for (int u = u0 - 5; u <= u0 + 5; ++u) {
      if (u < 0 || v < 0 || u >= image.cols || v >= image.rows) continue;
      const double w = image.at<uchar>(v, u);
      sum += w;
      weighted += w * Eigen::Vector2d(u, v);
    }
  }
  return sum > 0.0 ? Eigen::Vector2d(weighted / sum) : Eigen::Vector2d(-1e9, -1e9);
}

// Points at 3 m in front of the rectified left camera, on a grid of its pixels (away from the
// borders), are drawn into both distorted images; after rectification each dot is found within
// 0.2 px of the point's rectified projection.
void CheckRectification(CameraModelType type, const std::vector<double>& left_params,
                        const std::vector<double>& right_params) {
  const int width = 640;
  const int height = 480;
  factors::CameraRig rig;
  rig.AddCamera("cam0", factors::Camera::Create(type, width, height, left_params), factors::SE3d());
  rig.AddCamera("cam1", factors::Camera::Create(type, width, height, right_params),
                factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.004, -0.01, 0.003)),
                              Eigen::Vector3d(0.1, 0.002, -0.001)));
  const StereoRectifier rectifier(rig);
  ASSERT_TRUE(rectifier.remaps());
  const factors::CameraRig& rect = rectifier.rectified_rig();
  std::vector<Eigen::Vector3d> points_in_body;
  for (double v = 60.0; v <= height - 60.0; v += 60.0) {
    for (double u = 60.0; u <= width - 60.0; u += 70.0) {
      Eigen::Vector3d bearing;
      ASSERT_TRUE(rect.camera(0).Unproject(Eigen::Vector2d(u, v), &bearing));
      points_in_body.push_back(rect.body_from_cam(0) * (3.0 / bearing.z() * bearing));
    }
  }
  std::vector<Eigen::Vector2d> rectified[2];
  std::vector<Eigen::Vector2d> distorted[2];
  for (const Eigen::Vector3d& p : points_in_body) {
    for (int side = 0; side < 2; ++side) {
      Eigen::Vector2d uv_rect, uv;
      ASSERT_TRUE(rect.camera(side).Project(rect.body_from_cam(side).Inverse() * p, &uv_rect));
      ASSERT_TRUE(rig.camera(side).Project(rig.body_from_cam(side).Inverse() * p, &uv));
      rectified[side].push_back(uv_rect);
      distorted[side].push_back(uv);
    }
  }
  cv::Mat left_rect, right_rect;
  rectifier.Rectify(DrawDots(width, height, distorted[0]), DrawDots(width, height, distorted[1]),
                    &left_rect, &right_rect);
  const cv::Mat* images[2] = {&left_rect, &right_rect};
  double max_error = 0.0;
  double max_distortion = 0.0;  // how far rectification moves the dots, for scale
  for (std::size_t i = 0; i < points_in_body.size(); ++i) {
    for (int side = 0; side < 2; ++side) {
      const Eigen::Vector2d found = Centroid(*images[side], rectified[side][i]);
      max_error = std::max(max_error, (found - rectified[side][i]).norm());
      max_distortion = std::max(max_distortion, (distorted[side][i] - rectified[side][i]).norm());
    }
    EXPECT_NEAR(rectified[0][i].y(), rectified[1][i].y(), 1e-6) << "point " << i;  // same row
  }
  EXPECT_LE(max_error, 0.2) << "over " << points_in_body.size() << " points per image";
  EXPECT_GT(max_distortion, 10.0);
}

TEST(StereoRectifier, RadialTangentialK3Rig) {
  // TUM RGB-D fr1's colour camera and a slightly different twin.
  CheckRectification(CameraModelType::kRadialTangentialK3,
                     {517.3, 516.5, 318.6, 255.3, 0.2624, -0.9531, -0.0054, 0.0026, 1.1633},
                     {520.9, 521.0, 325.1, 249.7, 0.2312, -0.7849, -0.0033, -0.0001, 0.9172});
}

TEST(StereoRectifier, RationalRig) {
  CheckRectification(
      CameraModelType::kRational,
      {400.0, 401.0, 320.5, 240.5, -0.25, 0.08, 0.0012, -0.0008, 0.01, 0.05, 0.01, 0.002},
      {402.0, 400.0, 318.0, 242.0, -0.2, 0.05, 0.001, 0.0005, 0.005, 0.08, 0.02, 0.001});
}

TEST(StereoRectifier, RadialTangentialRig) {
  CheckRectification(
      CameraModelType::kRadialTangential,
      {458.654, 457.296, 320.215, 248.375, -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05},
      {457.587, 456.134, 319.891, 248.908, -0.28368365, 0.07451284, -0.00010473, -3.55590700e-05});
}

}  // namespace
}  // namespace cairn::frontend
