// Stereo: rectification of a calibrated pair and sub-pixel stereo matching along image rows.
//
// Rectification (StereoRectifier): for cameras (left, right) of a rig, OpenCV's stereoRectify
// (pinhole, radtan, radtan5, rational: the model's coefficients are OpenCV's distCoeffs of 4, 5
// or 8; fisheye::stereoRectify for equidistant) computes the rotations
// rect_l_from_cam_l, rect_r_from_cam_r and one pinhole camera K shared by both rectified images,
// with the right optical centre at x = +baseline in the left rectified frame (alpha = 0: every
// rectified pixel is valid). The rectified rig has two PINHOLE cameras with
//   body_from_rect_l = body_from_cam_l * rect_l_from_cam_l^-1 (and the same on the right),
// so that epipolar lines are image rows and a point at depth z (left rectified frame) has
// disparity d = u_l - u_r = fx * baseline / z. A pair that is already rectified (two pinhole
// cameras, equal intrinsics, equal orientation, baseline along x) is passed through untouched.
//
// Stereo matching (ComputeStereoMatches, after ORB-SLAM's Frame::ComputeStereoMatches): for every
// left keypoint, the right keypoints within `row_tolerance * scale` rows, at an octave within +-1
// and a disparity in [min_disparity, max_disparity] are candidates; the best descriptor distance
// below max_descriptor_distance wins. Sub-pixel refinement: sum of absolute differences of a
// (2 w + 1)^2 window along the row (+-search_range pixels) in the rectified images, then a
// parabola through the best SAD and its neighbours. Matches whose SAD exceeds 1.5 * 1.4 *
// median SAD are dropped.
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/features.h"

namespace cairn::frontend {

class StereoRectifier {
 public:
  // Rectifies cameras `left` and `right` of `rig`. Throws std::invalid_argument when they do not
  // exist, differ in image size, or have no baseline.
  StereoRectifier(const factors::CameraRig& rig, int left = 0, int right = 1);

  // The rectified rig: "cam0" (left) and "cam1" (right), pinhole.
  const factors::CameraRig& rectified_rig() const { return rectified_rig_; }
  double fx() const { return fx_; }
  double baseline() const { return baseline_; }
  // True when images are remapped (false for an already rectified pair).
  bool remaps() const { return remaps_; }
  // Rectified copies of a pair (CV_8UC1); the input when no remap is needed.
  void Rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_rect,
               cv::Mat* right_rect) const;
  // One image of the pair: side 0 = left, 1 = right.
  void RectifyOne(int side, const cv::Mat& image, cv::Mat* rectified) const;

 private:
  factors::CameraRig rectified_rig_;
  double fx_ = 0.0;
  double baseline_ = 0.0;
  bool remaps_ = false;
  cv::Mat map_left_x_, map_left_y_, map_right_x_, map_right_y_;
};

struct StereoMatchingOptions {
  float row_tolerance = 2.0f;             // rows, times the keypoint's scale
  float min_disparity = 0.0f;             // pixels
  float max_disparity = 120.0f;           // pixels
  float max_descriptor_distance = 75.0f;  // Hamming bits (or L2 for float descriptors)
  int window_radius = 5;                  // SAD window half-size, pixels
  int search_range = 5;                   // SAD search +-pixels along the row
  void Check() const;
};

// Per left keypoint: u of its match in the right rectified image, or -1. Descriptors of both sets
// must be of the same type.
std::vector<float> ComputeStereoMatches(const FeatureSet& left, const FeatureSet& right,
                                        const cv::Mat& left_image, const cv::Mat& right_image,
                                        const StereoMatchingOptions& options);

}  // namespace cairn::frontend
