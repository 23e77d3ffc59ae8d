// Descriptor distance between two features of FeatureSets of the same type: Hamming bits
// (kHamming) or Euclidean distance (kL2). Used by stereo matching and triangulation.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include <opencv2/core.hpp>

#include "cairn/frontend/features.h"

namespace cairn::frontend {

inline float DescriptorDistance(const cv::Mat& a, int row_a, const cv::Mat& b, int row_b,
                                DescriptorMetric metric) {
  if (metric == DescriptorMetric::kHamming) {
    const uint8_t* pa = a.ptr<uint8_t>(row_a);
    const uint8_t* pb = b.ptr<uint8_t>(row_b);
    const int bytes = a.cols;
    int bits = 0;
    int k = 0;
    for (; k + 8 <= bytes; k += 8) {
      std::uint64_t x, y;
      std::memcpy(&x, pa + k, 8);
      std::memcpy(&y, pb + k, 8);
      bits += __builtin_popcountll(x ^ y);
    }
    for (; k < bytes; ++k) bits += __builtin_popcount(static_cast<unsigned>(pa[k] ^ pb[k]));
    return static_cast<float>(bits);
  }
  const float* pa = a.ptr<float>(row_a);
  const float* pb = b.ptr<float>(row_b);
  float s = 0.0f;
  for (int k = 0; k < a.cols; ++k) s += (pa[k] - pb[k]) * (pa[k] - pb[k]);
  return std::sqrt(s);
}

inline float DescriptorDistance(const FeatureSet& a, int i, const FeatureSet& b, int j) {
  return DescriptorDistance(a.descriptors, i, b.descriptors, j, a.metric);
}

}  // namespace cairn::frontend
