// ALIKE feature extractor on ONNX Runtime (plugin "alike"; docs/alike.md).
//
// Model: the ONNX export of scripts/export_alike.py (ALIKE, Zhao et al. 2022, published weights):
//   input  `image`          [1,1,H,W] float32, gray in [0,1], H and W multiples of 32 (dynamic)
//   output `score_map`      [1,1,H,W] float32 in (0,1)
//          `descriptor_map` [1,D,H,W] float32, unit L2 norm over D at every pixel
//          (D = 64 alike-t, 96 alike-s, 128 alike-n / alike-l)
//
// Pipeline of Extract(gray, mask):
//  1. The 8-bit image is resized (INTER_AREA when shrinking, INTER_LINEAR otherwise) to
//     input_width x input_height (0 x 0 = native size), divided by 255 and zero-padded at the
//     bottom/right to multiples of 32 (ALIKE's extract_dense_map); the outputs are cropped back.
//  2. DKD (ALIKE's soft_detect.py), on the network-resolution score map S (w x h):
//     - NMS: SimpleNms(S, radius) (max pooling with a (2 radius + 1)^2 window, two suppression
//       rounds, as SuperPoint's simple_nms);
//     - border removal: rows/columns < radius + 1 and >= h - radius / w - radius are dropped;
//     - selection: top_k > 0 -> the top_k NMS maxima; top_k == 0 -> the maxima with score >
//       score_threshold (or, when there are none, > the mean of S), at most n_limit of them, best
//       first;
//     - sub_pixel: soft-argmax over the (2 radius + 1)^2 patch of S around each maximum,
//       residual = sum_k softmax((S_k - max) / 0.1) * offset_k, and the keypoint's score is S
//       sampled bilinearly there; otherwise the integer position and S there.
//  3. Descriptors: the descriptor map sampled bilinearly at the keypoint (pixel coordinates of the
//     network grid, align_corners semantics: pixel centres at integer coordinates) and
//     L2-normalised.
//  4. Keypoints are mapped to full resolution x_full = (x + 0.5) W_full / w - 0.5 (same for y),
//     those outside `mask` dropped, and the set reduced to max_keypoints by a uniform spatial
//     selection (cells of cell_size px, 0 = automatic; every cell's best first, then every cell's
//     second best, ...).
//  5. FeatureSet: descriptor_type "alike", CV_32F D-column unit rows (kL2); Keypoint::response =
//     score, size = (2 radius + 1) * full/net scale, octave 0, no orientation.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/frontend/feature_extractor.h"
#include "cairn/frontend/registry.h"
#include "cairn/plugins/onnx_runtime/dense_features.h"
#include "cairn/plugins/onnx_runtime/onnx_model.h"

namespace cairn::plugins::alike {

// Descriptor width of an ALIKE configuration ("alike-t" 64, "alike-s" 96, "alike-n" 128,
// "alike-l" 128); 0 for "auto". Throws std::invalid_argument for other names.
int AlikeDescriptorDim(const std::string& model_kind);

struct AlikeOptions {
  std::string model;                // ONNX file (plugin option "model"), required
  std::string model_kind = "auto";  // auto, alike-t, alike-s, alike-n, alike-l (checks D)
  int input_width = 0;              // network input size; both 0 (native) or both >= 32
  int input_height = 0;
  int radius = 2;                // NMS / soft-argmax radius, in [1, 8]
  int top_k = 1000;              // > 0: top-k maxima; 0: threshold mode
  float score_threshold = 0.2f;  // threshold mode, in [0, 1)
  int n_limit = 5000;            // threshold mode: at most this many, >= 1
  bool sub_pixel = true;         // soft-argmax refinement
  int max_keypoints = 1000;      // budget after the uniform selection, >= 1
  float cell_size = 0.0f;        // selection cells (full-res px), >= 0; 0 = automatic
  int threads = 2;               // ONNX Runtime intra-op threads, >= 1

  // The extractor's plugin options (keys = field names; plugin_options.h).
  static const frontend::OptionSchema<AlikeOptions>& Schema();
  void Check() const;  // throws std::invalid_argument naming the field
  // Schema().Parse(options).
  static AlikeOptions FromPluginOptions(const frontend::PluginOptions& options);
};

// Network-resolution detections (before the mapping to full resolution and the selection).
struct AlikeDetections {
  std::vector<cv::Point2f> keypoints;  // network pixels
  std::vector<float> scores;
  cv::Mat descriptors;  // CV_32F, one unit row per keypoint
};

// ALIKE's simple_nms (the same as SuperPoint's): onnx_runtime::SimpleNms (dense_features.h).
using onnx_runtime::SimpleNms;

// DKD + descriptor sampling (steps 2-3 above) on a score map (CV_32FC1, h x w) and a descriptor
// map (D planes of h x w floats, channel-major, as the model outputs them).
AlikeDetections DetectAndDescribe(const cv::Mat& score_map, const float* descriptor_map, int dim,
                                  const AlikeOptions& options);

class AlikeExtractor final : public frontend::FeatureExtractor {
 public:
  // Loads and validates the model; throws std::invalid_argument naming the model file and the
  // tensor (missing file, inputs/outputs not as above, D not the one of model_kind),
  // std::runtime_error without ONNX Runtime.
  explicit AlikeExtractor(const AlikeOptions& options);

  frontend::FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask = cv::Mat()) override;
  std::string name() const override { return "alike"; }

  int descriptor_dim() const { return dim_; }  // -1 until known when the model's D is dynamic
  const AlikeOptions& options() const { return options_; }
  cv::Size NetworkSize(cv::Size image_size) const;
  // Runs the model on a float image in [0,1] (CV_32FC1, any size; padded internally); returns the
  // cropped score map and fills `descriptor_map` (D x h x w floats).
  cv::Mat RunNetwork(const cv::Mat& image01, std::vector<float>* descriptor_map);
  // Network-resolution output of the last Extract call (before mapping and selection).
  const AlikeDetections& last_network_output() const { return last_; }

 private:
  AlikeOptions options_;
  std::unique_ptr<onnx_runtime::OnnxModel> model_;
  int dim_ = -1;
  AlikeDetections last_;
  std::vector<float> descriptor_map_;
};

}  // namespace cairn::plugins::alike
