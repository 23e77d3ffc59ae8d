// MaskProvider: the plugin kind that says where in an image features may lie (static-region
// masks), for the dynamic-scene front-end (dynamic_filter.h, docs/dynamic.md).
//
// A provider turns one camera-0 image (and, for the ground-truth provider, the dataset's own
// per-frame dynamic mask) into a static-region mask: CV_8UC1 of the image's size, 255 where
// features may be extracted, 0 on (potentially) moving objects. The FrameBuilder passes it to the
// extractor's mask argument (FeatureExtractor::Extract), so no feature is extracted, tracked or
// triangulated there (SAM-SLAM: "feature points in the dynamic region are invalidated").
//
// Plugins of this kind (registry.h serves it without any edit of the registry):
//   ground_truth_mask  the dataset's masks (cairn sim's mav0/camN/mask/<ns>.png,
//                      rgbd/mask/<s>.png, read by io with DatasetOptions::load_masks)
//   onnx_segmentation  a semantic-segmentation ONNX model and a list of dynamic class ids
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace cairn::frontend {

// What a provider sees of one frame.
struct MaskRequest {
  std::int64_t frame_id = -1;  // the tracker's frame id (0, 1, ...)
  double timestamp = 0.0;      // seconds
  cv::Mat image;               // camera 0 as given to the tracker (CV_8UC1 grey or CV_8UC3 BGR)
  // The dataset's dynamic mask of camera 0 (CV_8UC1, non-zero on moving objects), or empty when
  // the dataset has none or the caller did not load it.
  cv::Mat dataset_mask;
};

// "frame 12 (t = 1.650000000 s)": how errors name a frame.
std::string DescribeFrame(const MaskRequest& request);

class MaskProvider {
 public:
  static constexpr const char* kPluginKind = "mask provider";  // registry.h
  virtual ~MaskProvider() = default;

  // The static-region mask of the frame (see the header comment). Throws std::invalid_argument
  // naming the frame (DescribeFrame) when the input it needs is missing or has the wrong size.
  virtual cv::Mat StaticMask(const MaskRequest& request) = 0;

  // Whether StaticMask needs MaskRequest::dataset_mask (callers then load the dataset's masks).
  virtual bool NeedsDatasetMasks() const { return false; }

  // The registry name of the plugin ("ground_truth_mask", ...).
  virtual std::string name() const = 0;
};

// Throws std::invalid_argument "<who>: <frame>: <what> is WxH (type), the image is WxH" unless
// `mask` is a CV_8UC1 image of `image`'s size. For providers and their callers.
void CheckMaskSize(const cv::Mat& mask, const cv::Mat& image, const MaskRequest& request,
                   const std::string& who, const std::string& what);

// The static-region mask of a dynamic mask (non-zero = dynamic): 255 where `dynamic` is 0 after
// growing the dynamic region by `dilation` pixels (a square of side 2 dilation + 1; 0: none).
cv::Mat StaticFromDynamic(const cv::Mat& dynamic, int dilation);

}  // namespace cairn::frontend
