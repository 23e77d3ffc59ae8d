// SuperPoint post-processing in C++ (for raw-head exports) and SL-SLAM's feature selection.
//
// SuperPoint (DeTone, Malisiewicz, Rabinovich, "SuperPoint: Self-Supervised Interest Point
// Detection and Description", CVPRW 2018); the conventions are those of the LightGlue / LightGlue-
// ONNX SuperPoint (cvg/LightGlue superpoint.py), which the published end-to-end exports bake in:
//
//  semi [65, hc, wc] logits at 1/8 resolution (hc = floor(H/8) after three 2x2 poolings)
//   -> softmax over the 65 channels, drop channel 64 (the "no keypoint" dustbin)
//   -> depth-to-space: channel c = 8 r + s of cell (i, j) is pixel (8 i + r, 8 j + s) of a
//      [8 hc, 8 wc] score map (ONNX DepthToSpace, mode DCR)
//   -> simple_nms with radius R: max pooling over (2R+1)^2 windows, keep the local maxima, then
//      twice: suppress the neighbourhoods of kept maxima and add the new maxima of the rest
//   -> border removal: scores of the `remove_borders` outermost rows/columns set to -1
//   -> keypoints = pixels with score > threshold, in row-major order, then sorted by decreasing
//      score (ties: row-major order; ONNX TopK) and cut to max_keypoints
//   -> descriptors: desc [256, hc, wc] L2-normalised per cell, bilinearly sampled (GridSample,
//      align_corners = true) at the keypoint with SuperPoint's coordinate convention
//        u = (x - 3.5) / (8 wc - 4.5) * 2 - 1,  v = (y - 3.5) / (8 hc - 4.5) * 2 - 1
//      i.e. the cell column p = (u + 1) / 2 * (wc - 1), and L2-normalised again.
// Keypoint coordinates are integer pixels (x = column, y = row) of the network input.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/plugins/onnx_runtime/dense_features.h"

namespace cairn::plugins::superpoint_lightglue {

inline constexpr int kSuperPointCell = 8;
inline constexpr int kSuperPointDescriptorDim = 256;
inline constexpr int kSuperPointBinaryBytes = kSuperPointDescriptorDim / 8;

// Keypoints, scores and descriptors at network resolution.
struct SuperPointDetections {
  std::vector<cv::Point2f> keypoints;  // (x, y) network-input pixels
  std::vector<float> scores;           // detector probability in (0, 1]
  cv::Mat descriptors;                 // CV_32F, one unit row per keypoint (empty if none)
  int size() const { return static_cast<int>(keypoints.size()); }
};

struct RawHeadOptions {
  float threshold = 0.0005f;  // keep scores > threshold (LightGlue's detection_threshold)
  int nms_radius = 4;         // >= 0
  int remove_borders = 4;     // >= 0 pixels
  int max_keypoints = 0;      // 0 = no limit
  void Check() const;         // throws std::invalid_argument naming the field
};

// The [8 hc, 8 wc] CV_32F score map of the logits semi (65 * hc * wc floats, channel-major).
cv::Mat SuperPointScoreMap(const float* semi, int hc, int wc);

// simple_nms (see above) of a CV_32F map; radius >= 0: onnx_runtime::SimpleNms
// (dense_features.h, shared with the alike plugin).
using onnx_runtime::SimpleNms;

// Border removal, threshold, sort, top-k of an NMS'd score map (no descriptors).
SuperPointDetections SelectKeypoints(const cv::Mat& nms_scores, const RawHeadOptions& options);

// Descriptors (N x dim, CV_32F unit rows) sampled from the coarse map desc (dim * hc * wc floats,
// channel-major, not necessarily normalised) at `keypoints` (network-input pixels).
cv::Mat SampleDescriptors(const float* desc, int dim, int hc, int wc,
                          const std::vector<cv::Point2f>& keypoints);

// The whole raw-head post-processing: semi [65,hc,wc] and desc [dim,hc,wc].
SuperPointDetections PostProcessRawHeads(const float* semi, const float* desc, int dim, int hc,
                                         int wc, const RawHeadOptions& options);

// SL-SLAM's adaptive detection threshold (their released code): from the scores of the frame's
// candidate keypoints (mean m, population standard deviation s) and the number of matches of the
// previous frame n,
//   th = m - 0.6 s - 0.02 / (1 + exp(-0.02 (n - 270)))
// clamped to [min_threshold, max_threshold]. The match term is a sigmoid in n: about 0 when the
// last frame had few matches (n << 270) and 0.02 when it had many (n >> 270), so the threshold
// follows the frame's own score distribution (low-contrast frames, whose scores are low, keep
// their keypoints) and is lowered by up to 0.02 while tracking is healthy. Empty `scores` ->
// min_threshold.
struct AdaptiveThresholdOptions {
  double std_weight = 0.6;        // weight of s
  double match_term = 0.02;       // amplitude of the match-count term
  double match_slope = 0.02;      // slope of its sigmoid (1 / matches)
  double match_centre = 270.0;    // centre of its sigmoid (matches)
  double min_threshold = 0.0005;  // lower clamp, >= 0
  double max_threshold = 1.0;     // upper clamp, >= min_threshold
  void Check() const;
};
double AdaptiveThreshold(const std::vector<float>& scores, int last_matches,
                         const AdaptiveThresholdOptions& options = {});

// Feature selection to a budget with a uniform spatial distribution: the image
// (width x height pixels) is divided into square cells of `cell_size` pixels; each cell's
// keypoints are ranked by decreasing score; round k takes the k-th best keypoint of every cell
// (best scores first within the round) until `budget` keypoints are chosen. Returns the indices
// of the chosen keypoints in selection order; all of them (sorted by score) when
// budget >= points.size(). Ties are broken by index. cell_size > 0, budget >= 0.
std::vector<int> SelectUniform(const std::vector<cv::Point2f>& points,
                               const std::vector<float>& scores, cv::Size image_size,
                               float cell_size, int budget);

// Binarised descriptors for bag-of-words place recognition: bit d of row i is set iff
// descriptors(i, d) > 0; bit d is bit (d % 8) (least significant first) of byte d / 8.
// CV_32F N x D (D a multiple of 8) -> CV_8U N x D/8 (256 -> 32 bytes, Hamming metric).
cv::Mat BinarizeDescriptors(const cv::Mat& descriptors);

}  // namespace cairn::plugins::superpoint_lightglue
