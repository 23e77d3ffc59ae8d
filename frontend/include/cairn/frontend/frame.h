// Frame: one time step of the tracker, the features of its images and what tracking made of them.
//
// Camera 0 of the tracking rig is the tracking camera: its features are the ones associated with
// landmarks. Stereo: camera 1 (the right rectified image) only provides right_u per camera-0
// feature. RGB-D: depth per camera-0 feature from the registered depth image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/backend/map.h"
#include "cairn/factors/se3.h"
#include "cairn/factors/visual_measurement.h"
#include "cairn/frontend/features.h"

namespace cairn::frontend {

enum class SensorMode { kMono, kStereo, kRgbd };
// "mono", "stereo", "rgbd".
const char* ToString(SensorMode mode);
// Throws std::invalid_argument listing the known names.
SensorMode SensorModeFromString(const std::string& name);

// kInertialOnly: vision failed but an initialised IMU carries the pose (the motion prior hook's
// prediction), for up to TrackerOptions::max_inertial_only_seconds.
enum class TrackingState { kNotInitialized, kOk, kLost, kInertialOnly };
// "not_initialized", "ok", "lost", "inertial_only".
const char* ToString(TrackingState state);

struct Frame {
  std::int64_t id = -1;
  double timestamp = 0.0;  // seconds
  // The images as tracked (CV_8UC1; stereo: rectified left and right, the right one only once
  // stereo matching is done).
  std::vector<cv::Mat> images;
  // Stereo: the unrectified right image while its matching is deferred (empty once done).
  cv::Mat pending_right;
  // Features per camera (stereo: [left, right] once matched; otherwise one set).
  std::vector<FeatureSet> features;
  // Per feature of camera 0: u in the right rectified image (stereo, -1 when unmatched), the
  // depth along camera 0's axis in metres (stereo from disparity, RGB-D measured; -1 when none),
  // the associated landmark (-1 when none) and whether pose optimisation rejected it.
  std::vector<float> right_u;
  std::vector<float> depth;
  std::vector<backend::LandmarkId> landmarks;
  std::vector<bool> outliers;
  // world_from_body estimate (valid when has_pose).
  factors::SE3d world_from_body;
  bool has_pose = false;
  // The keyframe this frame is expressed relative to (for trajectory refresh), -1 before one.
  backend::KeyframeId reference_keyframe = -1;

  int num_features() const { return features.empty() ? 0 : features[0].size(); }
  // Features with a landmark that is not an outlier.
  int NumTracked() const;
  // Resizes the per-feature vectors to num_features() (right_u/depth -1, landmarks -1).
  void ResetAssociations();
  // Drops every landmark association (landmarks -1, no outliers); stereo/depth data stay.
  void ClearLandmarks();
};

// The measurement of camera-0 feature i of `frame` (factors/visual_measurement.h): its pixel with
// sigma = pixel_sigma * keypoint scale; stereo (mode kStereo, right_u[i] >= 0): the right pixel in
// camera 1 on the same row; RGB-D (mode kRgbd, depth[i] > 0): the depth with
// depth_sigma = depth_sigma_factor * depth^2 (m).
factors::VisualMeasurement FeatureMeasurement(const Frame& frame, int i, SensorMode mode,
                                              double pixel_sigma, double depth_sigma_factor);

// The features `indices` of `set` as a new set (same metric, type, levels, image size).
FeatureSet FeatureSubset(const FeatureSet& set, const std::vector<int>& indices);
// The scale of pyramid level `octave` (clamped to the set's levels; 1 without levels).
float LevelScale(const FeatureSet& set, int octave);

}  // namespace cairn::frontend
