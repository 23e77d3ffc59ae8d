// DynamicFeatureFilter: geometric rejection of features on moving objects, after SAM-SLAM §III
// (Li et al., "SAM-SLAM", Sci. Rep. 2024; equation numbers below are the paper's).
//
// Per frame, for the camera-0 features of the current image (pixels, camera.h convention):
//  1. Optical flow (eq. 1-9): pyramidal Lucas-Kanade (cv::calcOpticalFlowPyrLK) from each current
//     keypoint back into the previous image gives a track (p_prev, p_cur) and its flow
//     f_k = p_cur - p_prev [px]. Keypoints LK cannot follow stay untracked (kept, not tested).
//  2. Flow test (eq. 10): v_thre = mean |f_k| over the tracks (the scene's motion speed; the
//     features already lie outside any masked region). A track is dynamic by flow when
//     |f_k| >= flow_factor * v_thre and |f_k| >= v_thre + flow_margin. The paper's rule is
//     flow_factor = 1, flow_margin = 0 applied to semantic candidates only; on every feature of a
//     moving camera that would reject about half of the static ones, hence the factor.
//     The camera is stationary when the median |f_k| < stationary_flow: then the epipolar and
//     depth tests have no baseline and a track is dynamic when |f_k| > stationary_dynamic_flow.
//  3. Epipolar test (eq. 11-12): the tracks with |f_k| <= ransac_flow_factor * v_thre (static-
//     looking) give, by RANSAC (cv::findFundamentalMat, 8-point), the matrix F between the
//     NORMALISED coordinates x = (X/Z, Y/Z, 1) of both images (the camera's Unproject removes
//     the distortion, so F is an essential matrix up to noise, E = [t]x R). For each track the
//     epipolar line of x_prev in the current image is L = (A, B, C) = F x_prev (eq. 11) and
//     d = |x_cur^T F x_prev| / sqrt(A^2 + B^2) (eq. 12), converted to pixels with the mean focal
//     length; d > epipolar_threshold [px] is dynamic. A point moving in its epipolar plane stays
//     on its epipolar line and passes this test.
//  4. Depth test, RGB-D (eq. 13-15): with the depth images of both frames, the static tracks'
//     previous 3D points X_prev = z_prev * x_prev and current normalised points give the metric
//     motion cur_from_prev = (R, t) by PnP RANSAC (cv::solvePnPRansac). The paper's dep' (eq. 13,
//     the distance of the past point from the camera) is here the predicted depth
//     dep' = [R X_prev + t]_z, comparable with the depth image; dep = depth(p_cur) (eq. 14);
//     dep_err = dep / |dep - dep'| (eq. 15). A track with dep_err < depth_ratio_threshold (a
//     relative depth error above 1 / depth_ratio_threshold) is dynamic. Depths are read at the
//     rounded pixel and only where the 3x3 neighbourhood is within max_depth_spread of it
//     (depth edges are not tested).
//  5. Temporal consistency (Filter only; not in the paper): a feature that passes the tests but
//     whose LK track starts within propagation_radius of a feature rejected in the previous frame
//     is rejected too (kPropagated), for up to propagation_frames frames after the last frame a
//     test fired on that track (0: off). An object whose motion a test sees only now and then
//     (along its epipolar lines, too slow for one frame) stays rejected in between.
//  6. Region consistency (not in the paper; SAM-SLAM decides per segmented region): a feature not
//     rejected yet (tracked or not) whose neighbours within region_radius pixels are at least
//     min_region_neighbours and at least region_ratio of them rejected is rejected too (kRegion):
//     the points of one moving object whose own motion happens to lie along their epipolar lines.
//     region_radius = 0 turns it off.
// A feature is rejected when any test finds it dynamic. Masks (mask_provider.h) are applied
// before this filter through the extractor's mask argument: features on a masked object are not
// extracted at all (the paper's "feature points in the dynamic region are invalidated").
//
// Units: pixels, metres (depth along the camera's z axis), milliseconds for time.
// Not thread-safe (it keeps the previous frame's pyramid and depth).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "cairn/factors/camera.h"
#include "cairn/frontend/features.h"
#include "cairn/frontend/plugin_options.h"

namespace cairn::frontend {

struct DynamicFilterOptions {
  // Lucas-Kanade.
  int lk_window = 9;           // window side [px], odd, >= 5 (15: 2.5x the time)
  int lk_levels = 3;           // pyramid levels above the image, in [0, 8]
  int lk_iterations = 20;      // per level, >= 1
  double lk_min_eigen = 1e-3;  // minimum eigenvalue of the window's gradient matrix, >= 0
  // Flow test (eq. 10).
  double flow_factor = 4.0;              // dynamic when |f| >= flow_factor * v_thre, >= 1
  double flow_margin = 3.0;              // ... and |f| >= v_thre + flow_margin [px], >= 0
  double ransac_flow_factor = 2.0;       // static-looking: |f| <= this * v_thre, >= 1
  double stationary_flow = 0.3;          // median |f| below: stationary camera [px], >= 0
  double stationary_dynamic_flow = 1.0;  // stationary camera: dynamic above [px], > 0
  // Epipolar test (eq. 11-12).
  double epipolar_threshold = 1.0;   // [px], > 0
  double ransac_confidence = 0.999;  // in (0, 1)
  int min_tracks = 15;               // fewer static-looking tracks: no epipolar / depth test, >= 8
  // Depth test (eq. 13-15), RGB-D only.
  bool depth_test = true;
  double depth_ratio_threshold = 20.0;  // dynamic when dep_err < this, > 1
  double max_depth_spread = 0.05;       // relative spread allowed in the 3x3 neighbourhood, > 0
  // Temporal consistency (step 5).
  int propagation_frames = 3;       // frames a rejection carries along its track, >= 0
  double propagation_radius = 2.0;  // [px], > 0
  // Region consistency (step 6).
  double region_radius = 0.0;     // [px], >= 0 (0: off)
  double region_ratio = 0.5;      // in (0, 1]
  int min_region_neighbours = 4;  // >= 1
  // Throws std::invalid_argument naming the bad field ("dynamic.<field> ...").
  void Check() const;
};

// The dynamic-scene stage of the FrameBuilder (config `dynamic:`, docs/dynamic.md): a mask
// provider's static-region mask into the extractor, then this filter on camera 0's features;
// rejected features are removed from the frame (never associated, tracked or triangulated).
struct DynamicSceneOptions {
  bool enabled = false;        // master switch: nothing below runs when false
  bool geometric = true;       // the geometric filter on camera 0
  std::string mask_provider;   // mask-provider plugin name (mask_provider.h), "" for none
  PluginOptions mask_options;  // the provider's options
  DynamicFilterOptions filter;
  // Outputs of `cairn run` (system/dataset_runner.h): a debug image (features coloured by
  // DrawDynamicReport) every debug_every frames into <out>/dynamic_debug/ (0: none; > 0 also
  // keeps DynamicFrameReport::image), and the report's counts against the dataset's ground-truth
  // masks (the dataset is then read with load_masks).
  int debug_every = 0;
  bool ground_truth_counts = false;
  bool NeedsDatasetMasks() const {
    return enabled && (ground_truth_counts || mask_provider == "ground_truth_mask");
  }
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Why a feature was rejected (or not).
// kPropagated: the feature passed the tests but its LK track starts on a feature rejected in the
// previous frame (temporal consistency, step 5 of the header comment).
enum class DynamicReason : std::uint8_t {
  kStatic,
  kUntracked,
  kFlow,
  kEpipolar,
  kDepth,
  kPropagated,
  kRegion
};
// "static", "untracked", "flow", "epipolar", "depth", "propagated", "region".
const char* ToString(DynamicReason reason);
// Whether `reason` rejects the feature (flow, epipolar, depth, propagated).
inline bool IsRejected(DynamicReason reason) {
  return reason == DynamicReason::kFlow || reason == DynamicReason::kEpipolar ||
         reason == DynamicReason::kDepth || reason == DynamicReason::kPropagated ||
         reason == DynamicReason::kRegion;
}

// One correspondence of a feature between the previous and the current image.
struct FeatureTrack {
  Eigen::Vector2d previous = Eigen::Vector2d::Zero();  // [px] in the previous image
  Eigen::Vector2d current = Eigen::Vector2d::Zero();   // [px] in the current image
  double previous_depth = -1.0;  // [m] along z in the previous frame, <= 0: none
  double current_depth = -1.0;   // [m] along z in the current frame, <= 0: none
  bool tracked = true;           // false: LK lost it (not tested, kept)
};

struct DynamicFilterResult {
  std::vector<DynamicReason> reason;  // per feature
  std::vector<FeatureTrack> tracks;   // per feature (the LK tracks; empty on the first frame)
  int num_tracked = 0;
  int num_flow = 0;      // rejected by each test (a feature counts once, first test that fired:
  int num_epipolar = 0;  // flow, then epipolar, then depth)
  int num_depth = 0;
  double flow_threshold = 0.0;  // v_thre [px] (eq. 10)
  bool stationary = false;      // the camera did not move (median flow < stationary_flow)
  bool has_epipolar = false;    // F was estimated (the epipolar test ran)
  bool has_pose = false;        // R, t were estimated (the depth test ran)
  Eigen::Matrix3d fundamental = Eigen::Matrix3d::Zero();   // F of normalised coordinates
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // cur_from_prev
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // cur_from_prev [m]
  double time_ms = 0.0;

  int num_propagated = 0;  // Filter only
  int num_region = 0;
  int num_rejected() const {
    return num_flow + num_epipolar + num_depth + num_propagated + num_region;
  }
  bool dynamic(int i) const { return IsRejected(reason[static_cast<std::size_t>(i)]); }
};

// What the dynamic-scene stage did to one frame (FrameBuilder::last_dynamic_report()).
struct DynamicFrameReport {
  bool ran = false;       // the stage is enabled (the counts below mean something)
  int extracted = 0;      // camera-0 features before the filter
  int rejected_flow = 0;  // removed by each test
  int rejected_epipolar = 0;
  int rejected_depth = 0;
  int rejected_propagated = 0;
  int rejected_region = 0;
  double masked_fraction = 0.0;  // of the image the mask provider masked out, in [0, 1]
  double mask_ms = 0.0;          // the mask provider
  double filter_ms = 0.0;        // the geometric filter (LK included)
  // Against the dataset's ground-truth dynamic mask, when one was given (has_truth): features
  // extracted on moving objects and how many of them were rejected, and the same for the rest.
  bool has_truth = false;
  double truth_fraction = 0.0;  // of the image the ground-truth mask covers, in [0, 1]
  int truth_dynamic = 0;
  int truth_dynamic_rejected = 0;
  int truth_static = 0;
  int truth_static_rejected = 0;
  // Per extracted feature: its pixel in the tracking image, the reason, the LK track's pixel in
  // the previous image (meaningful unless kUntracked).
  std::vector<cv::Point2f> keypoints;
  std::vector<DynamicReason> reasons;
  std::vector<cv::Point2f> previous;
  cv::Mat image;  // the tracking image, with debug_every > 0
  int rejected() const {
    return rejected_flow + rejected_epipolar + rejected_depth + rejected_propagated +
           rejected_region;
  }
};

// The debug image of a report: `report.image` in colour, features green (static), yellow
// (untracked), red (rejected: flow), magenta (epipolar), blue (depth), with the counts.
cv::Mat DrawDynamicReport(const DynamicFrameReport& report);

// ---- the equations, for tests and reuse -------------------------------------------------------

// Eq. 10's threshold: the mean flow magnitude over the tracked tracks (0 when none).
double MeanFlow(const std::vector<FeatureTrack>& tracks);
// Eq. 11: the epipolar line F x1 = (A, B, C) of x1 (homogeneous, z = 1) in the second image.
Eigen::Vector3d EpipolarLine(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1);
// Eq. 12: |x2^T F x1| / sqrt(A^2 + B^2), in the units of x2 (infinity when A = B = 0).
double EpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1,
                        const Eigen::Vector2d& x2);
// Eq. 13 (as a depth): the depth in the current camera of the previous point X_prev =
// previous_depth * (x1, 1) moved by cur_from_prev = (R, t).
double PredictedDepth(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector2d& x1,
                      double previous_depth);
// Eq. 15: dep / |dep - dep'| (infinity when equal); larger = more consistent.
double DepthErrorRatio(double depth, double predicted_depth);

class DynamicFeatureFilter {
 public:
  // `camera`: the tracking camera of the images (its Unproject gives normalised coordinates).
  // Calls options.Check().
  DynamicFeatureFilter(const DynamicFilterOptions& options, const factors::Camera& camera);

  // The tests of steps 2-4 and the region consistency of step 6 on given tracks (no images):
  // reason per track.
  DynamicFilterResult Classify(std::vector<FeatureTrack> tracks) const;

  // Steps 1-6 on the current image: LK from `keypoints` into the previous image given to the
  // last call, the tests, propagation, region consistency. `gray` CV_8UC1 of the camera's size;
  // `depth` CV_32FC1 [m] of the same size or empty (no depth test). The first call (or after Reset)
  // tracks nothing: every feature is kUntracked. Keeps this image's pyramid and depth for the next
  // call. Throws std::invalid_argument for a wrong image type or size.
  DynamicFilterResult Filter(const cv::Mat& gray, const std::vector<Keypoint>& keypoints,
                             const cv::Mat& depth = cv::Mat());

  // Forgets the previous image (the next Filter tracks nothing).
  void Reset();

  const DynamicFilterOptions& options() const { return options_; }

 private:
  // Normalised coordinates of pixel uv (false outside the model's domain).
  bool Normalize(const Eigen::Vector2d& uv, Eigen::Vector2d* x) const;
  void FlowTest(DynamicFilterResult* r, std::vector<bool>* static_looking) const;
  void EpipolarTest(const std::vector<Eigen::Vector2d>& x_prev,
                    const std::vector<Eigen::Vector2d>& x_cur,
                    const std::vector<bool>& static_looking, DynamicFilterResult* r) const;
  void DepthTest(const std::vector<Eigen::Vector2d>& x_prev,
                 const std::vector<Eigen::Vector2d>& x_cur, DynamicFilterResult* r) const;
  // Depth at pixel uv of `depth` (CV_32FC1) when valid and locally smooth, else -1.
  double SampleDepth(const cv::Mat& depth, const Eigen::Vector2d& uv) const;

  DynamicFilterOptions options_;
  factors::Camera camera_;
  double focal_ = 1.0;  // mean focal length [px], normalised -> pixel distances
  // Steps 2-4.
  DynamicFilterResult ClassifyTests(std::vector<FeatureTrack> tracks) const;
  // Step 6 on the classified tracks (their current pixels).
  void RegionTest(DynamicFilterResult* r) const;
  // Step 5: marks kPropagated from previous_rejected_, then keeps this frame's rejections.
  void Propagate(const std::vector<Keypoint>& keypoints, DynamicFilterResult* r);

  std::vector<cv::Mat> previous_pyramid_;
  cv::Mat previous_depth_;
  struct Rejection {
    cv::Point2f pixel;
    int age = 0;  // frames since a test fired on this track
  };
  std::vector<Rejection> previous_rejected_;
};

}  // namespace cairn::frontend
