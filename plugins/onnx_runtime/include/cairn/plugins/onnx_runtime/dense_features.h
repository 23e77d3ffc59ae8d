// Post-processing shared by the dense-map ONNX feature extractors (plugins superpoint_lightglue and
// alike; library cairn::onnx_runtime, plugins/onnx_runtime/). Both networks output a per-pixel
// score map at (a fixed fraction of) the network-input resolution; these are the steps around the
// network that the two extractors do identically.
//
// Coordinates: pixel (x, y) = (column, row), pixel centres at integer coordinates. Keypoints are
// detected on the network grid (w x h, the image resized to the network size) and mapped back to
// the full-resolution image (W x H) by matching pixel areas (the centre convention of cv::resize):
//   x_full = (x + 0.5) W / w - 0.5,   y_full = (y + 0.5) H / h - 0.5.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace cairn::plugins::onnx_runtime {

// Max pooling of a CV_32F map with a (2 radius + 1)^2 window, stride 1, centred on every pixel;
// pixels outside the map are ignored (torch max_pool2d with -inf padding). radius >= 0.
cv::Mat MaxPool(const cv::Mat& scores, int radius);

// Non-maximum suppression by iterated max pooling, SuperPoint's simple_nms (also ALIKE's):
//   M0   = (S == MaxPool(S))                         local maxima of S
//   then twice:
//     Sup  = MaxPool(M) > 0                          the windows of the kept maxima
//     S'   = S with Sup set to 0
//     M    = M | ((S' == MaxPool(S')) & !Sup)        new maxima outside those windows
//   result = S where M, 0 elsewhere.
// `scores` CV_32FC1 (any size), radius >= 0; throws std::invalid_argument otherwise.
cv::Mat SimpleNms(const cv::Mat& scores, int radius);

// The 8-bit image resized to the network input size `net`: cv::INTER_AREA when shrinking in both
// directions, cv::INTER_LINEAR otherwise; the image itself (shared, no copy) when the sizes agree.
cv::Mat ResizeToNetwork(const cv::Mat& gray, cv::Size net);

// Network-grid keypoint -> full-resolution image coordinates (formula above).
struct NetworkToImage {
  NetworkToImage(cv::Size net, cv::Size image);
  cv::Point2f operator()(const cv::Point2f& p) const;
  float sx;  // W / w
  float sy;  // H / h
};

// Full-resolution candidates: the detections mapped to the image, filtered; `source` is the index
// of each candidate in the network-resolution detections.
struct ImageCandidates {
  std::vector<cv::Point2f> points;  // full-resolution pixels (not clamped)
  std::vector<float> scores;
  std::vector<int> source;
};

// Maps `keypoints` (network grid of size `net`) to the image of size `image` and keeps those with
// scores[i] >= min_score (compared in double) whose nearest pixel (rounded, clamped to the image)
// is non-zero in `mask` (CV_8U of the image size; empty = no mask).
ImageCandidates MapToImage(const std::vector<cv::Point2f>& keypoints,
                           const std::vector<float>& scores, cv::Size net, cv::Size image,
                           const cv::Mat& mask, double min_score);

// Automatic cell size of the uniform feature selection: 2 sqrt(W H / max_keypoints) pixels (about
// 4 cells per keypoint of the budget). max_keypoints >= 1.
float AutomaticCellSize(cv::Size image, int max_keypoints);

}  // namespace cairn::plugins::onnx_runtime
