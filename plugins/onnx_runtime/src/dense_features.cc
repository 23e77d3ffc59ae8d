#include "cairn/plugins/onnx_runtime/dense_features.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace cairn::plugins::onnx_runtime {

cv::Mat MaxPool(const cv::Mat& scores, int radius) {
  cv::Mat out;
  cv::dilate(scores, out,
             cv::getStructuringElement(cv::MORPH_RECT, {2 * radius + 1, 2 * radius + 1}), {-1, -1},
             1, cv::BORDER_CONSTANT, cv::Scalar(-std::numeric_limits<float>::infinity()));
  return out;
}

cv::Mat SimpleNms(const cv::Mat& scores, int radius) {
  if (scores.type() != CV_32FC1) throw std::invalid_argument("SimpleNms: scores must be CV_32F");
  if (radius < 0) throw std::invalid_argument("SimpleNms: radius must be >= 0");
  cv::Mat max_mask = scores == MaxPool(scores, radius);  // CV_8U 0/255
  for (int iteration = 0; iteration < 2; ++iteration) {
    cv::Mat mask_f;
    max_mask.convertTo(mask_f, CV_32F, 1.0 / 255.0);
    const cv::Mat supp_mask = MaxPool(mask_f, radius) > 0.0f;
    cv::Mat supp_scores = scores.clone();
    supp_scores.setTo(0.0f, supp_mask);
    const cv::Mat new_max = supp_scores == MaxPool(supp_scores, radius);
    max_mask |= new_max & ~supp_mask;
  }
  cv::Mat out = cv::Mat::zeros(scores.size(), CV_32F);
  scores.copyTo(out, max_mask);
  return out;
}

cv::Mat ResizeToNetwork(const cv::Mat& gray, cv::Size net) {
  if (net == gray.size()) return gray;
  const bool shrink = net.width <= gray.cols && net.height <= gray.rows;
  cv::Mat resized;
  cv::resize(gray, resized, net, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return resized;
}

NetworkToImage::NetworkToImage(cv::Size net, cv::Size image)
    : sx(static_cast<float>(image.width) / static_cast<float>(net.width)),
      sy(static_cast<float>(image.height) / static_cast<float>(net.height)) {}

cv::Point2f NetworkToImage::operator()(const cv::Point2f& p) const {
  return {(p.x + 0.5f) * sx - 0.5f, (p.y + 0.5f) * sy - 0.5f};
}

ImageCandidates MapToImage(const std::vector<cv::Point2f>& keypoints,
                           const std::vector<float>& scores, cv::Size net, cv::Size image,
                           const cv::Mat& mask, double min_score) {
  const NetworkToImage to_image(net, image);
  ImageCandidates out;
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    if (scores[i] < min_score) continue;
    const cv::Point2f p = to_image(keypoints[i]);
    const int px = std::clamp(static_cast<int>(std::lround(p.x)), 0, image.width - 1);
    const int py = std::clamp(static_cast<int>(std::lround(p.y)), 0, image.height - 1);
    if (!mask.empty() && mask.at<uint8_t>(py, px) == 0) continue;
    out.points.push_back(p);
    out.scores.push_back(scores[i]);
    out.source.push_back(static_cast<int>(i));
  }
  return out;
}

float AutomaticCellSize(cv::Size image, int max_keypoints) {
  return 2.0f * std::sqrt(static_cast<float>(image.width) * image.height / max_keypoints);
}

}  // namespace cairn::plugins::onnx_runtime
