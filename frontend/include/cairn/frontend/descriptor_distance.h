// Descriptor distance between two features of FeatureSets of the same type: Hamming bits
// (kHamming) or Euclidean distance (kL2), through the one implementation in
// cairn/core/descriptor_distance.h. Used by stereo matching and triangulation.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "cairn/core/descriptor_distance.h"
#include "cairn/frontend/features.h"

namespace cairn::frontend {

inline float DescriptorDistance(const cv::Mat& a, int row_a, const cv::Mat& b, int row_b,
                                DescriptorMetric metric) {
  if (metric == DescriptorMetric::kHamming) {
    return static_cast<float>(
        core::HammingDistance(a.ptr<std::uint8_t>(row_a), b.ptr<std::uint8_t>(row_b), a.cols));
  }
  return core::L2Distance(a.ptr<float>(row_a), b.ptr<float>(row_b), a.cols);
}

inline float DescriptorDistance(const FeatureSet& a, int i, const FeatureSet& b, int j) {
  return DescriptorDistance(a.descriptors, i, b.descriptors, j, a.metric);
}

}  // namespace cairn::frontend
