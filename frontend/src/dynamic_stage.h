// Internal: the dynamic-scene stage of the FrameBuilder (dynamic_filter.h DynamicSceneOptions):
// the mask provider's static-region mask for the extractor, then the geometric filter on the
// extracted camera-0 features, whose rejected ones it removes from the set; the frame's
// DynamicFrameReport (with ground-truth counts when the dataset's mask is given).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include <opencv2/core.hpp>

#include "cairn/factors/camera.h"
#include "cairn/frontend/dynamic_filter.h"
#include "cairn/frontend/features.h"
#include "cairn/frontend/mask_provider.h"
#include "cairn/frontend/registry.h"

namespace cairn::frontend::internal {

class DynamicStage {
 public:
  // `camera`: the tracking camera 0 (rectified for stereo). Creates the mask provider (unknown
  // names throw std::invalid_argument listing the known ones).
  DynamicStage(const DynamicSceneOptions& options, const factors::Camera& camera,
               const PluginRegistry& plugins);

  // Starts a frame: checks `dataset_mask` (empty, or CV_8UC1 of `image`'s size: else an error
  // naming the frame), runs the mask provider on camera 0's `image` and returns its static mask
  // mapped into the tracking image by `to_tracking` (identity when null), or an empty Mat without
  // a provider. Keeps the dataset mask (mapped the same way) as the ground truth of the frame.
  cv::Mat BeginFrame(std::int64_t frame_id, double timestamp, const cv::Mat& image,
                     const cv::Mat& dataset_mask,
                     const std::function<cv::Mat(const cv::Mat&)>& to_tracking);
  // The geometric filter on `features` of the tracking image `gray` (depth: CV_32FC1 registered
  // to it, or empty): removes the rejected features and fills the report.
  void Filter(const cv::Mat& gray, const cv::Mat& depth, FeatureSet* features);

  const DynamicFrameReport& report() const { return report_; }

 private:
  DynamicSceneOptions options_;
  std::unique_ptr<MaskProvider> provider_;
  std::unique_ptr<DynamicFeatureFilter> filter_;
  cv::Mat truth_;  // the frame's dataset mask in the tracking image (empty: none)
  DynamicFrameReport report_;
};

}  // namespace cairn::frontend::internal
