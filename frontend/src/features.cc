#include "cairn/frontend/features.h"

#include <stdexcept>
#include <string>

#include "cairn/core/enum_names.h"
#include "cairn/frontend/feature_extractor.h"

namespace cairn::frontend {

namespace {
constexpr core::EnumNames<DescriptorMetric, 2> kMetricNames(
    "descriptor metric",
    {{{DescriptorMetric::kHamming, "hamming"}, {DescriptorMetric::kL2, "l2"}}});
}  // namespace

const char* ToString(DescriptorMetric metric) { return kMetricNames.ToString(metric); }

DescriptorMetric DescriptorMetricFromString(const std::string& name) {
  return kMetricNames.FromString(name);
}

void FeatureSet::Check() const {
  const int n = size();
  if (n > 0 && descriptors.rows != n) {
    throw std::invalid_argument("FeatureSet: descriptors has " + std::to_string(descriptors.rows) +
                                " rows for " + std::to_string(n) + " keypoints");
  }
  if (!descriptors.empty()) {
    const int depth = descriptors.depth();
    if (descriptors.channels() != 1) {
      throw std::invalid_argument("FeatureSet: descriptors must have one channel");
    }
    if (metric == DescriptorMetric::kHamming && depth != CV_8U) {
      throw std::invalid_argument("FeatureSet: metric hamming needs CV_8U descriptors");
    }
    if (metric == DescriptorMetric::kL2 && depth != CV_32F) {
      throw std::invalid_argument("FeatureSet: metric l2 needs CV_32F descriptors");
    }
  }
  if (level_scales.empty()) {
    throw std::invalid_argument("FeatureSet: level_scales is empty");
  }
  const int num_levels = static_cast<int>(level_scales.size());
  for (int i = 0; i < n; ++i) {
    const Keypoint& kp = keypoints[i];
    if (!(kp.x >= -0.5f && kp.y >= -0.5f && kp.x <= image_size.width - 0.5f &&
          kp.y <= image_size.height - 0.5f)) {
      throw std::invalid_argument("FeatureSet: keypoint " + std::to_string(i) + " (" +
                                  std::to_string(kp.x) + ", " + std::to_string(kp.y) +
                                  ") outside the image_size");
    }
    if (kp.octave < 0 || kp.octave >= num_levels) {
      throw std::invalid_argument("FeatureSet: keypoint " + std::to_string(i) + " octave " +
                                  std::to_string(kp.octave) + " outside level_scales");
    }
  }
}

void CheckExtractorInput(const cv::Mat& gray, const cv::Mat& mask, const std::string& who) {
  if (gray.empty()) throw std::invalid_argument(who + ": empty image");
  if (gray.type() != CV_8UC1) {
    throw std::invalid_argument(who + ": image must be CV_8UC1 (8-bit grey), got type " +
                                std::to_string(gray.type()));
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gray.size())) {
    throw std::invalid_argument(who + ": mask must be empty or CV_8UC1 of the image size");
  }
}

}  // namespace cairn::frontend
