#include "cairn/frontend/mask_provider.h"

#include <cstdio>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace cairn::frontend {

std::string DescribeFrame(const MaskRequest& request) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), " (t = %.9f s)", request.timestamp);
  return "frame " + std::to_string(request.frame_id) + buffer;
}

void CheckMaskSize(const cv::Mat& mask, const cv::Mat& image, const MaskRequest& request,
                   const std::string& who, const std::string& what) {
  if (mask.type() == CV_8UC1 && mask.size() == image.size()) return;
  throw std::invalid_argument(who + ": " + DescribeFrame(request) + ": " + what + " is " +
                              std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                              (mask.type() == CV_8UC1 ? "" : " (not CV_8UC1)") + ", the image is " +
                              std::to_string(image.cols) + "x" + std::to_string(image.rows));
}

cv::Mat StaticFromDynamic(const cv::Mat& dynamic, int dilation) {
  cv::Mat grown = dynamic;
  if (dilation > 0) {
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * dilation + 1, 2 * dilation + 1));
    cv::dilate(dynamic, grown, kernel);
  }
  cv::Mat static_mask;
  cv::compare(grown, 0, static_mask, cv::CMP_EQ);  // 255 where not dynamic
  return static_mask;
}

}  // namespace cairn::frontend
