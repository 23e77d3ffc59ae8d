// Mask provider "onnx_segmentation": semantic segmentation on ONNX Runtime, SAM-SLAM's coarse
// segmentation step (a network labels every pixel; the labels of potentially moving classes,
// e.g. people, are masked out).
//
// Model contract (checked when the model loads, errors naming the file and the tensor):
//   input  one float32 tensor [1, C, H, W], C = 1 (grey) or 3 (RGB), values in [0, 1]; H, W
//          fixed, or dynamic (then input_width x input_height, or the image's size when 0);
//   output one float32 tensor [1, K, h, w] of class scores (logits or probabilities), K >= 2;
//          h, w may differ from H, W (a strided head): the label map is resized to the image with
//          nearest-neighbour sampling.
// Per frame: the image is converted (BGR -> RGB or grey), resized to H x W (area), scaled to
// [0, 1]; label = argmax_k score_k per output pixel; dynamic where the label is one of
// dynamic_classes; static mask = not dynamic after dilation (mask_provider.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/frontend/mask_provider.h"
#include "cairn/frontend/plugin_options.h"

namespace cairn::plugins::onnx_runtime {
class OnnxModel;
}

namespace cairn::plugins::onnx_segmentation {

struct OnnxSegmentationOptions {
  std::string model;            // path of the ONNX file (required)
  std::string dynamic_classes;  // comma-separated class ids in [0, K), at least one ("15,7")
  int input_width = 0;          // network size for dynamic models (0 and 0: the image's size)
  int input_height = 0;
  int dilation = 4;  // pixels the dynamic region grows by
  int threads = 1;   // ONNX Runtime intra-op threads

  static const frontend::OptionSchema<OnnxSegmentationOptions>& Schema();
  void Check() const;
  // The parsed dynamic_classes (throws std::invalid_argument naming the bad item).
  std::vector<int> DynamicClasses() const;
};

class OnnxSegmentationProvider : public frontend::MaskProvider {
 public:
  // Loads and checks the model; throws std::invalid_argument for bad options or a model that does
  // not meet the contract (a class id >= K included), std::runtime_error without ONNX Runtime.
  explicit OnnxSegmentationProvider(const OnnxSegmentationOptions& options);
  ~OnnxSegmentationProvider() override;

  cv::Mat StaticMask(const frontend::MaskRequest& request) override;
  std::string name() const override { return "onnx_segmentation"; }

  // The per-pixel labels of `image` at the image's size (CV_32SC1), for tests and tools.
  cv::Mat Labels(const cv::Mat& image);
  int num_classes() const { return num_classes_; }

 private:
  OnnxSegmentationOptions options_;
  std::vector<bool> is_dynamic_;  // per class
  std::unique_ptr<onnx_runtime::OnnxModel> model_;
  std::string input_name_, output_name_;
  int channels_ = 1;
  int num_classes_ = 0;
  int fixed_width_ = -1, fixed_height_ = -1;  // the model's input size, -1 when dynamic
};

}  // namespace cairn::plugins::onnx_segmentation
