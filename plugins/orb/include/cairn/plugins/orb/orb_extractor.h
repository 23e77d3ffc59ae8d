// ORB feature extractor (plugin "orb"), after ORB-SLAM2/3's ORBextractor.
//
// Algorithm (Rublee et al., "ORB: an efficient alternative to SIFT or SURF", ICCV 2011;
// Mur-Artal et al., "ORB-SLAM", T-RO 2015):
//  1. Scale pyramid: level l is the input resized by 1 / scale_factor^l (bilinear), l < num_levels.
//  2. Per level, FAST-9 corners (with non-maximum suppression) at least kEdgeThreshold pixels from
//     the level border. The level is divided into cells of about cell_size pixels; a cell keeps
//     its corners at initial_fast_threshold, or, when it has none, FAST runs again on the cell at
//     min_fast_threshold (the per-cell adaptive threshold: weakly textured cells still
//     contribute). Corners outside the optional mask (looked up at full resolution) are dropped.
//     Frame-to-frame threshold adaptation: each level's first-pass threshold aims at
//     target_corners_per_feature first-pass corners per feature of the level's share. The first
//     Extract call settles it on its image (from initial_fast_threshold up in steps of 4 while
//     the count exceeds 1.5 times the aim); later calls move it by 2: up (to at most
//     max_fast_threshold) above 1.5 times the aim, down (to initial_fast_threshold) below it /
//     1.5. On corner-dense, noisy texture this keeps the strongest corners and cuts FAST's
//     non-maximum suppression work; on ordinary images it stays at initial_fast_threshold. A
//     cell without corners at a raised threshold tries initial_fast_threshold before
//     min_fast_threshold. max_fast_threshold == initial_fast_threshold turns it off (Extract is
//     then stateless).
//  3. Uniform distribution: level l gets a share of num_features proportional to
//     (1/scale_factor)^l; its corners are distributed with ORB-SLAM's quad-tree (nodes split until
//     there are as many nodes as the share, then the strongest corner of each node is kept).
//  4. Orientation: intensity centroid over a circular patch of radius 15 pixels at the level,
//     angle = atan2(m01, m10).
//  5. Descriptor: rotated BRIEF, 256 bits (32 bytes, CV_8U), computed by OpenCV's ORB with the
//     keypoint's angle on the Gaussian-smoothed level (OpenCV's learned pattern, the one ORB-SLAM
//     and its DBoW2 vocabularies use).
// Keypoints are returned in full-resolution pixels (level coordinates times scale_factor^l),
// level by level; Keypoint::size = 31 * scale.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "cairn/frontend/feature_extractor.h"
#include "cairn/frontend/registry.h"

namespace cairn::plugins::orb {

// Pixels between a keypoint and the border of its pyramid level (room for the rotated 31x31
// BRIEF patch and the smoothing kernel).
inline constexpr int kEdgeThreshold = 19;
inline constexpr int kPatchSize = 31;

struct OrbExtractorOptions {
  int num_features = 1000;          // target number of keypoints over all levels, >= 1
  double scale_factor = 1.2;        // ratio between consecutive pyramid levels, > 1
  int num_levels = 8;               // pyramid levels, in [1, 32]
  int initial_fast_threshold = 20;  // FAST threshold tried first in every cell, in [1, 255]
  int min_fast_threshold = 7;       // fallback threshold for cells with no corner, in [1, initial]
  int max_fast_threshold = 40;      // cap of the adapted threshold, in [initial, 255]
  int target_corners_per_feature = 8;  // first-pass corners aimed at per feature, >= 1
  int cell_size = 35;                  // side of the adaptive-threshold cells (pixels), >= 8
  // Threads per Extract call, 1 or 2: the pyramid levels split into two groups of about equal
  // pixel count (the keypoints and their order do not depend on it).
  int num_threads = 2;

  // The plugin options (keys = field names), their docs and checks (plugin_options.h).
  static const frontend::OptionSchema<OrbExtractorOptions>& Schema();
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
  // Schema().Parse(options): defaults for absent keys; unknown keys and bad values are errors.
  static OrbExtractorOptions FromPluginOptions(const frontend::PluginOptions& options);
};

class OrbExtractor final : public frontend::FeatureExtractor {
 public:
  explicit OrbExtractor(const OrbExtractorOptions& options = OrbExtractorOptions());

  frontend::FeatureSet Extract(const cv::Mat& gray, const cv::Mat& mask = cv::Mat()) override;
  std::string name() const override { return "orb"; }
  void SetMaxThreads(int threads) override;

  const OrbExtractorOptions& options() const { return options_; }
  // Features assigned to each level (sum num_features).
  const std::vector<int>& features_per_level() const { return features_per_level_; }
  // First-pass FAST threshold of each level for the next Extract call (step 2 above).
  const std::vector<int>& fast_thresholds() const { return fast_thresholds_; }

 private:
  // Per-thread scratch; orb computes descriptors only (one level at a time).
  struct LevelScratch {
    cv::Ptr<cv::ORB> orb;
    std::vector<cv::KeyPoint> corners, cell_corners;
  };
  struct LevelResult {
    std::vector<frontend::Keypoint> keypoints;
    cv::Mat descriptors;
    int first_pass_corners = 0;
    int threshold = 0;  // the first pass's
  };
  // Steps 2-5 on pyramid level l (pyramid_ built).
  // First-pass corners aimed at on level l (step 2).
  double CornerAim(int l) const {
    return static_cast<double>(options_.target_corners_per_feature) * features_per_level_[l];
  }
  // settle: the first call, which raises the level's threshold until its count is in the band.
  void ExtractLevel(int l, const cv::Mat& gray, const cv::Mat& mask, bool settle,
                    LevelScratch* scratch, LevelResult* result) const;
  // The steps of ExtractLevel (orb_extractor.cc).
  struct LevelGrid;
  using MaskTest = std::function<bool(const cv::KeyPoint&)>;  // true: masked out
  // FAST over the level at its threshold (settle: raised until the count is in the band);
  // returns the threshold used.
  int FirstPassCorners(int l, const cv::Mat& image, const MaskTest& masked_out, bool settle,
                       std::vector<cv::KeyPoint>* corners) const;
  // FAST again at the fallback thresholds in the cells that got no corner.
  void FillEmptyCells(const cv::Mat& image, const LevelGrid& grid, int threshold,
                      const MaskTest& masked_out, LevelScratch* scratch) const;
  void Orient(const cv::Mat& image, std::vector<cv::KeyPoint>* keypoints) const;
  // Descriptors and the keypoints in full-resolution pixels (to_full: the level's scale).
  void Describe(int l, const cv::Mat& image, const std::vector<cv::KeyPoint>& selected,
                cv::Point2f to_full, LevelScratch* scratch, LevelResult* result) const;

  OrbExtractorOptions options_;
  std::vector<float> level_scales_;
  std::vector<int> features_per_level_;
  std::vector<int> umax_;  // half-widths of the circular orientation patch, per row
  std::vector<int> fast_thresholds_;
  bool settled_ = false;  // after the first Extract call
  std::vector<cv::Mat> pyramid_;
  std::vector<LevelScratch> scratch_;
  int threads_ = 1;  // options_.num_threads capped by SetMaxThreads
};

// Quad-tree distribution (ORB-SLAM's DistributeOctTree): keeps at most `target` keypoints of
// `keypoints` spread over the rectangle [min_x, max_x) x [min_y, max_y), the strongest
// (largest response) of each quad-tree node. Exposed for tests.
std::vector<cv::KeyPoint> DistributeQuadTree(const std::vector<cv::KeyPoint>& keypoints,
                                             float min_x, float max_x, float min_y, float max_y,
                                             int target);

}  // namespace cairn::plugins::orb
