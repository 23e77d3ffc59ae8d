// Features: what every FeatureExtractor plugin produces and every Matcher consumes.
//
// Units and frames: keypoint positions are in pixels of the FULL-RESOLUTION input image, origin
// at the centre of the top-left pixel (OpenCV's convention, the same as the camera models in
// cairn/factors/camera_models.h). Plugins that work on a pyramid level or on a resized copy of
// the image map their keypoints back before returning them. Angles are in radians in [0, 2 pi),
// measured from the +x axis (columns) towards the +y axis (rows, downwards), i.e. clockwise as
// the image is displayed (OpenCV's KeyPoint::angle convention, in radians instead of degrees).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace cairn::frontend {

// How two descriptor rows are compared.
enum class DescriptorMetric {
  kHamming,  // CV_8U rows, bit count of a XOR b (ORB, BRIEF, binarised SuperPoint)
  kL2,       // CV_32F rows, Euclidean distance (SuperPoint, ALIKE, ...; usually unit-norm rows)
};
const char* ToString(DescriptorMetric metric);  // "hamming", "l2"
// Throws std::invalid_argument listing the known names.
DescriptorMetric DescriptorMetricFromString(const std::string& name);

struct Keypoint {
  float x = 0.0f;         // column, full-resolution pixels
  float y = 0.0f;         // row, full-resolution pixels
  int octave = 0;         // pyramid level it was detected on (0 = full resolution)
  float scale = 1.0f;     // scale of that level relative to level 0 (e.g. 1.2^octave), >= 1
  float angle = 0.0f;     // orientation, radians in [0, 2 pi); 0 when the detector has none
  float response = 0.0f;  // detector strength (FAST/Harris score, network score); larger = better
  float size = 0.0f;      // diameter of the described neighbourhood, full-resolution pixels

  cv::Point2f pt() const { return {x, y}; }
};

// The features of one image. Row i of `descriptors` describes keypoints[i].
struct FeatureSet {
  std::vector<Keypoint> keypoints;
  // One row per keypoint, any width: CV_8U (binary, kHamming; e.g. 32 bytes for ORB) or CV_32F
  // (float, kL2; e.g. 256 floats for SuperPoint). Empty (0 rows) when keypoints is empty.
  cv::Mat descriptors;
  DescriptorMetric metric = DescriptorMetric::kHamming;
  // Short name of the descriptor ("orb", "superpoint", ...): matchers reject sets they do not
  // understand, and two sets from different descriptors are never matched.
  std::string descriptor_type;
  // Whether Keypoint::angle is meaningful (rotation-consistency checks use it only then).
  bool has_orientation = false;
  // Size of the full-resolution image the keypoints live in (learned matchers normalise with it).
  cv::Size image_size;
  // Scale of each pyramid level relative to level 0 (level_scales[0] == 1); one entry for a
  // single-scale detector. Trackers use it to predict the octave of a projected landmark.
  std::vector<float> level_scales{1.0f};

  int size() const { return static_cast<int>(keypoints.size()); }
  bool empty() const { return keypoints.empty(); }

  // Throws std::invalid_argument when the set is inconsistent (descriptor rows != keypoints,
  // descriptor type not matching the metric, keypoints outside image_size, bad octave).
  void Check() const;
};

}  // namespace cairn::frontend
