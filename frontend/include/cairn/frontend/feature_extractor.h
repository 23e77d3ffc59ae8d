// FeatureExtractor: the plugin interface that turns an image into a FeatureSet.
//
// Created by name through the registry (registry.h); implementations live in plugins/<name>/.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "cairn/frontend/features.h"

namespace cairn::frontend {

class FeatureExtractor {
 public:
  static constexpr const char* kPluginKind = "feature extractor";  // registry.h
  virtual ~FeatureExtractor() = default;

  // Detects and describes features of `gray` (CV_8UC1, any size). `mask` (CV_8UC1, same size as
  // gray, or empty) marks with non-zero pixels where keypoints may lie. The returned keypoints
  // are in full-resolution pixels of `gray`; FeatureSet::image_size == gray.size().
  // Throws std::invalid_argument for an empty or non-CV_8UC1 image or a mask of another size.
  // Not thread-safe on one instance (plugins may keep buffers); use one extractor per thread.
  // Overrides repeat the same default (cv::Mat()) so that calls on the concrete class work too.
  virtual FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask = cv::Mat()) = 0;

  // The registry name of the plugin ("orb", "superpoint_lightglue", ...).
  virtual std::string name() const = 0;

  // Caps the threads one Extract call may use (>= 1), for a caller that runs several extractors
  // at once (the tracker's stereo pair gets 1 each). Plugins that do not thread ignore it.
  virtual void SetMaxThreads(int threads) { (void)threads; }

  // Tracking feedback: the number of features the tracker matched in the last frame (its
  // inliers after pose optimisation; 0 when lost or before the first frame), given before each
  // Extract. SL-SLAM's adaptive threshold uses it; plugins that do not adapt ignore it.
  virtual void SetLastMatchCount(int matches) { (void)matches; }
};

// Throws std::invalid_argument (naming `who`) unless gray is a non-empty CV_8UC1 image and mask
// is empty or a CV_8UC1 image of the same size. For implementations of Extract.
void CheckExtractorInput(const cv::Mat& gray, const cv::Mat& mask, const std::string& who);

}  // namespace cairn::frontend
