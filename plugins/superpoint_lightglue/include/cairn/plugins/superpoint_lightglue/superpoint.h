// SuperPoint feature extractor on ONNX Runtime (plugin "superpoint_lightglue"), for the
// published exports (docs/superpoint_lightglue.md):
//
//  - end-to-end (LightGlue-ONNX `superpoint.onnx`, SL-SLAM's release): input `image`
//    [1,1,H,W] float32 in [0,1]; outputs `keypoints` [1,N,2] int64 (x, y) network pixels,
//    `scores` [1,N] float32, `descriptors` [1,N,256] float32 (unit rows). The model's own
//    threshold / NMS / top-k apply; this class then applies its threshold (fixed or adaptive)
//    to the returned scores.
//  - raw heads (MagicLeap SuperPointPretrainedNetwork-style exports): input `image`; two outputs
//    [1,65,H/8,W/8] (detector logits) and [1,256,H/8,W/8] (coarse descriptors), found by shape
//    (any names; `semi`/`desc` in MagicLeap's demo). Post-processing in C++
//    (superpoint_postprocess.h).
// model_kind "auto" tells them apart by the outputs.
//
// Pipeline of Extract(gray, mask):
//  1. The 8-bit image is resized (cv::INTER_AREA when shrinking, INTER_LINEAR otherwise) to
//     input_width x input_height (SL-SLAM: 400 x 300; 0 x 0 = the image's own size, or the
//     model's fixed size when it has one) and divided by 255.
//  2. Inference; keypoints, scores, descriptors at network resolution.
//  3. Threshold: detection_threshold, or with adaptive_threshold SL-SLAM's per-frame threshold
//     th = mean - 0.6 std - 0.02 / (1 + exp(-0.02 (last_matches - 270))) of the candidate scores
//     (AdaptiveThreshold), with detection_threshold as its lower clamp; last_matches is set by
//     the caller through SetLastMatchCount (0 before the first call).
//  4. Keypoints are mapped to full resolution with the pixel-centre convention
//     x_full = (x + 0.5) * W_full / W_net - 0.5 (same for y), and those outside the mask dropped.
//  5. Feature selection: at most max_keypoints, spread uniformly over cells of cell_size
//     full-resolution pixels (SelectUniform; 0 = automatic, sqrt(W H / max_keypoints) * 2).
//  6. FeatureSet: descriptor_type "superpoint", CV_32F 256 unit rows (kL2), or with
//     binary_descriptors "superpoint_binary", CV_8U 32 bytes (kHamming, BinarizeDescriptors);
//     Keypoint::response = score, size = 8 * full/net scale, octave 0, no orientation.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/frontend/feature_extractor.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/superpoint_lightglue/onnx_model.h"
#include "cairn/plugins/superpoint_lightglue/superpoint_postprocess.h"

namespace cairn::plugins::superpoint_lightglue {

enum class SuperPointModelKind { kAuto, kEndToEnd, kRawHeads };
const char* ToString(SuperPointModelKind kind);  // "auto", "end2end", "raw"
SuperPointModelKind SuperPointModelKindFromString(const std::string& name);

struct SuperPointOptions {
  std::string model;  // path of the ONNX file (plugin option "extractor_model"), required
  SuperPointModelKind model_kind = SuperPointModelKind::kAuto;
  int input_width = 400;                // network input size; 0 and 0 = image (or fixed model) size
  int input_height = 300;               // both 0 or both >= 16
  float detection_threshold = 0.0005f;  // fixed threshold / lower clamp of the adaptive one
  bool adaptive_threshold = true;       // SL-SLAM's per-frame threshold
  AdaptiveThresholdOptions adaptive;    // its coefficients (min_threshold = detection_threshold)
  int nms_radius = 4;                   // raw heads only, >= 0
  int remove_borders = 4;               // raw heads only, >= 0
  int max_keypoints = 1000;             // budget after selection, >= 1
  float cell_size = 0.0f;               // selection cells (full-res px); 0 = automatic
  bool binary_descriptors = false;      // output 32-byte sign bits instead of floats
  int threads = 2;                      // ONNX Runtime intra-op threads, >= 1

  // The extractor's plugin options: extractor_model (-> model), model_kind, input_width,
  // input_height, detection_threshold, adaptive_threshold, nms_radius, remove_borders,
  // max_keypoints, cell_size, binary_descriptors, threads (plugin_options.h).
  static const frontend::OptionSchema<SuperPointOptions>& Schema();
  void Check() const;  // throws std::invalid_argument naming the field
  // Schema().Parse(options) (also sets adaptive.min_threshold = detection_threshold).
  static SuperPointOptions FromPluginOptions(const frontend::PluginOptions& options);
};

class SuperPointExtractor final : public frontend::FeatureExtractor {
 public:
  // Loads and validates the model. Throws std::invalid_argument (bad options, missing file,
  // inputs/outputs that match neither export kind, fixed input size != configured size) naming
  // the model file and tensor; std::runtime_error without ONNX Runtime.
  explicit SuperPointExtractor(const SuperPointOptions& options);

  frontend::FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask) override;
  std::string name() const override { return "superpoint_lightglue"; }

  // SL-SLAM's adaptive threshold uses the number of matches of the previous frame.
  void SetLastMatchCount(int matches) override { last_matches_ = matches; }
  // The threshold used by the last Extract call.
  double last_threshold() const { return last_threshold_; }
  // Network-resolution output of the last call (before thresholding/selection), for tests.
  const SuperPointDetections& last_network_output() const { return last_network_output_; }

  SuperPointModelKind model_kind() const { return kind_; }  // resolved (never kAuto)
  const SuperPointOptions& options() const { return options_; }
  // Network input size used for an image of `image_size`.
  cv::Size NetworkSize(cv::Size image_size) const;
  // Runs the model on a network-size float image in [0,1] (CV_32FC1) and returns the
  // network-resolution detections (model threshold / raw post-processing with
  // detection_threshold, no adaptive threshold, no selection).
  SuperPointDetections RunNetwork(const cv::Mat& image01);

 private:
  SuperPointOptions options_;
  std::unique_ptr<OnnxModel> model_;
  SuperPointModelKind kind_ = SuperPointModelKind::kEndToEnd;
  std::string semi_name_, desc_name_;         // raw-head output names
  int fixed_width_ = -1, fixed_height_ = -1;  // the model's fixed input size, if any
  int last_matches_ = 0;
  double last_threshold_ = 0.0;
  SuperPointDetections last_network_output_;
};

}  // namespace cairn::plugins::superpoint_lightglue
