#include "cairn/frontend/stereo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/frontend/descriptor_distance.h"

namespace cairn::frontend {

namespace {

void CameraToOpenCv(const factors::Camera& camera, cv::Mat* K, cv::Mat* D) {
  const std::vector<double>& p = camera.params();
  *K = (cv::Mat_<double>(3, 3) << p[0], 0, p[2], 0, p[1], p[3], 0, 0, 1);
  if (camera.model_type() == factors::CameraModelType::kPinhole) {
    *D = cv::Mat::zeros(1, 4, CV_64F);
  } else {
    *D = cv::Mat(1, static_cast<int>(p.size()) - 4, CV_64F);
    for (int i = 4; i < static_cast<int>(p.size()); ++i) D->at<double>(0, i - 4) = p[i];
  }
}

factors::SE3d RotationOnly(const cv::Mat& R) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = R.at<double>(r, c);
  }
  return factors::SE3d(factors::SO3d::FromMatrix(m), Eigen::Vector3d::Zero());
}

}  // namespace

StereoRectifier::StereoRectifier(const factors::CameraRig& rig, int left, int right) {
  if (left < 0 || right < 0 || left >= rig.num_cameras() || right >= rig.num_cameras() ||
      left == right) {
    throw std::invalid_argument("StereoRectifier: the rig has no cameras " + std::to_string(left) +
                                " and " + std::to_string(right));
  }
  const factors::Camera& cl = rig.camera(left);
  const factors::Camera& cr = rig.camera(right);
  if (cl.width() != cr.width() || cl.height() != cr.height()) {
    const auto size = [](const factors::Camera& c) {
      return std::to_string(c.width()) + "x" + std::to_string(c.height());
    };
    throw std::invalid_argument("StereoRectifier: the stereo images differ in size: camera '" +
                                rig.name(left) + "' is " + size(cl) + ", camera '" +
                                rig.name(right) + "' is " + size(cr) +
                                " (check the resolution in their calibration files)");
  }
  const factors::SE3d left_from_right = rig.CamFromCam(left, right);
  const double baseline = left_from_right.translation().norm();
  if (!(baseline > 1e-6)) throw std::invalid_argument("StereoRectifier: zero stereo baseline");

  const bool pinhole = cl.model_type() == factors::CameraModelType::kPinhole &&
                       cr.model_type() == factors::CameraModelType::kPinhole;
  const Eigen::Vector3d& t = left_from_right.translation();
  const double angle = left_from_right.rotation().Log().norm();
  if (pinhole && cl.params() == cr.params() && angle < 1e-9 && std::abs(t.y()) < 1e-9 &&
      std::abs(t.z()) < 1e-9 && t.x() > 0) {
    rectified_rig_.AddCamera("cam0", cl, rig.body_from_cam(left));
    rectified_rig_.AddCamera("cam1", cr, rig.body_from_cam(right));
    fx_ = cl.params()[0];
    baseline_ = t.x();
    remaps_ = false;
    return;
  }

  cv::Mat K1, D1, K2, D2;
  CameraToOpenCv(cl, &K1, &D1);
  CameraToOpenCv(cr, &K2, &D2);
  const factors::SE3d right_from_left = left_from_right.Inverse();
  const Eigen::Matrix3d Rrl = right_from_left.rotation().Matrix();
  cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = Rrl(r, c);
    T.at<double>(r, 0) = right_from_left.translation()[r];
  }
  const cv::Size size(cl.width(), cl.height());
  cv::Mat R1, R2, P1, P2, Q;
  const bool fisheye = cl.model_type() == factors::CameraModelType::kEquidistant;
  if (fisheye) {
    cv::fisheye::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q,
                               cv::CALIB_ZERO_DISPARITY, size, 0.0, 1.0);
    cv::fisheye::initUndistortRectifyMap(K1, D1, R1, P1, size, CV_16SC2, map_left_x_, map_left_y_);
    cv::fisheye::initUndistortRectifyMap(K2, D2, R2, P2, size, CV_16SC2, map_right_x_,
                                         map_right_y_);
  } else {
    cv::stereoRectify(K1, D1, K2, D2, size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0,
                      size);
    cv::initUndistortRectifyMap(K1, D1, R1, P1, size, CV_16SC2, map_left_x_, map_left_y_);
    cv::initUndistortRectifyMap(K2, D2, R2, P2, size, CV_16SC2, map_right_x_, map_right_y_);
  }
  fx_ = P1.at<double>(0, 0);
  baseline_ = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
  if (!(baseline_ > 0) || !std::isfinite(fx_)) {
    throw std::invalid_argument("StereoRectifier: rectification failed (is camera " +
                                std::to_string(left) + " the left one?)");
  }
  const std::vector<double> k = {P1.at<double>(0, 0), P1.at<double>(1, 1), P1.at<double>(0, 2),
                                 P1.at<double>(1, 2)};
  const factors::Camera rect =
      factors::Camera::Create(factors::CameraModelType::kPinhole, cl.width(), cl.height(), k);
  rectified_rig_.AddCamera("cam0", rect, rig.body_from_cam(left) * RotationOnly(R1).Inverse());
  rectified_rig_.AddCamera("cam1", rect, rig.body_from_cam(right) * RotationOnly(R2).Inverse());
  remaps_ = true;
}

void StereoRectifier::Rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_rect,
                              cv::Mat* right_rect) const {
  RectifyOne(0, left, left_rect);
  RectifyOne(1, right, right_rect);
}

void StereoRectifier::RectifyOne(int side, const cv::Mat& image, cv::Mat* rectified) const {
  if (side != 0 && side != 1) throw std::invalid_argument("StereoRectifier: side must be 0 or 1");
  if (!remaps_) {
    *rectified = image;
    return;
  }
  if (side == 0) {
    cv::remap(image, *rectified, map_left_x_, map_left_y_, cv::INTER_LINEAR);
  } else {
    cv::remap(image, *rectified, map_right_x_, map_right_y_, cv::INTER_LINEAR);
  }
}

void StereoMatchingOptions::Check() const {
  if (!(row_tolerance > 0)) throw std::invalid_argument("stereo.row_tolerance must be > 0");
  if (!(min_disparity >= 0) || !(max_disparity > min_disparity)) {
    throw std::invalid_argument("stereo.max_disparity must be > min_disparity >= 0");
  }
  if (!(max_descriptor_distance >= 0)) {
    throw std::invalid_argument("stereo.max_descriptor_distance must be >= 0");
  }
  if (window_radius < 1 || search_range < 1) {
    throw std::invalid_argument("stereo.window_radius and stereo.search_range must be >= 1");
  }
}

std::vector<float> ComputeStereoMatches(const FeatureSet& left, const FeatureSet& right,
                                        const cv::Mat& left_image, const cv::Mat& right_image,
                                        const StereoMatchingOptions& options) {
  std::vector<float> right_u(left.size(), -1.0f);
  if (left.empty() || right.empty()) return right_u;
  const int rows = left_image.rows;
  // Row index of the right keypoints.
  std::vector<std::vector<int>> row_index(rows);
  for (int j = 0; j < right.size(); ++j) {
    const Keypoint& kp = right.keypoints[j];
    const float r = options.row_tolerance * kp.scale;
    const int lo = std::max(0, static_cast<int>(std::floor(kp.y - r)));
    const int hi = std::min(rows - 1, static_cast<int>(std::ceil(kp.y + r)));
    for (int y = lo; y <= hi; ++y) row_index[y].push_back(j);
  }
  const int w = options.window_radius;
  const int L = options.search_range;
  std::vector<std::pair<int, int>> sads;  // (sad, left index)
  sads.reserve(left.size());
  std::vector<float> sad_value(left.size(), 0.0f);
  for (int i = 0; i < left.size(); ++i) {
    const Keypoint& kl = left.keypoints[i];
    const int y = static_cast<int>(std::lround(kl.y));
    if (y < 0 || y >= rows) continue;
    float best = std::numeric_limits<float>::max();
    int best_j = -1;
    for (int j : row_index[y]) {
      const Keypoint& kr = right.keypoints[j];
      if (std::abs(kr.octave - kl.octave) > 1) continue;
      const float d = kl.x - kr.x;
      if (d < options.min_disparity || d > options.max_disparity) continue;
      const float dist = DescriptorDistance(left, i, right, j);
      if (dist < best) {
        best = dist;
        best_j = j;
      }
    }
    if (best_j < 0 || best > options.max_descriptor_distance) continue;
    // Sub-pixel refinement by SAD along the row.
    const int ul = static_cast<int>(std::lround(kl.x));
    const int ur0 = static_cast<int>(std::lround(right.keypoints[best_j].x));
    if (y - w < 0 || y + w >= rows || ul - w < 0 || ul + w >= left_image.cols || ur0 - L - w < 0 ||
        ur0 + L + w >= right_image.cols) {
      continue;
    }
    const int center_l = left_image.at<uchar>(y, ul);
    std::vector<int> sad(2 * L + 1, 0);
    for (int k = -L; k <= L; ++k) {
      int s = 0;
      const int center_r = right_image.at<uchar>(y, ur0 + k);
      for (int dy = -w; dy <= w; ++dy) {
        const uchar* pl = left_image.ptr<uchar>(y + dy) + ul - w;
        const uchar* pr = right_image.ptr<uchar>(y + dy) + ur0 + k - w;
        for (int dx = 0; dx <= 2 * w; ++dx) {
          s += std::abs((pl[dx] - center_l) - (pr[dx] - center_r));
        }
      }
      sad[k + L] = s;
    }
    const int best_k = static_cast<int>(std::min_element(sad.begin(), sad.end()) - sad.begin());
    if (best_k == 0 || best_k == 2 * L) continue;
    const double s1 = sad[best_k - 1], s2 = sad[best_k], s3 = sad[best_k + 1];
    const double denom = 2.0 * (s1 + s3 - 2.0 * s2);
    if (denom <= 0) continue;
    const double delta = (s1 - s3) / denom;
    if (delta < -1 || delta > 1) continue;
    const float ur = static_cast<float>(ur0 + (best_k - L) + delta);
    const float disparity = kl.x - ur;
    if (disparity < options.min_disparity || disparity > options.max_disparity ||
        disparity <= 0.0f) {
      continue;
    }
    right_u[i] = ur;
    sads.emplace_back(static_cast<int>(s2), i);
  }
  if (sads.empty()) return right_u;
  std::vector<std::pair<int, int>> sorted = sads;
  const std::size_t median = sorted.size() / 2;  // the upper median
  std::nth_element(sorted.begin(), sorted.begin() + median, sorted.end());
  const double threshold = 1.5 * 1.4 * sorted[median].first;
  for (const auto& [s, i] : sads) {
    if (s > threshold) right_u[i] = -1.0f;
  }
  return right_u;
}

}  // namespace cairn::frontend
