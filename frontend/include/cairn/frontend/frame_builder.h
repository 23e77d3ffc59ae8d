// FrameBuilder: the first room of tracking, from the input images of one time step to a Frame
// with features and (stereo / RGB-D) depth per camera-0 feature.
//
//  - images are converted to 8-bit grey (BGR / BGRA accepted) and checked against the rig;
//  - stereo: both images are rectified (StereoRectifier; the tracking rig is the rectified
//    pair). The left image is extracted at once; the right one is kept unrectified in
//    Frame::pending_right until CompleteStereo() is called where depth is needed (deferred
//    matching), which rectifies and extracts it and matches the pair row by row
//    (ComputeStereoMatches): depth z = fx b / d for disparity d = u_left - u_right > 0 (fx in
//    pixels of the rectified pair, baseline b in metres). With stereo_every_frame the pair is
//    matched in Build(), the right image extracted in a persistent second thread when
//    parallel_extraction (its own extractor instance, so results are bit-identical run to run);
//  - RGB-D: depth is read from the registered CV_32FC1 depth image (metres) at the rounded
//    keypoint, kept when finite and in (min_depth, max_depth);
//  - mono / other cameras: features of camera 0 only.
// The body frame of the tracking rig is that of the input rig, except mono (TrackedBodyOffset).
//
// Dynamic scenes (options.dynamic, docs/dynamic.md): with dynamic.enabled, a mask provider's
// static-region mask of camera 0 goes into the extractor's mask argument (stereo: rectified with
// the image), then the geometric filter (dynamic_filter.h) removes camera-0 features it finds
// moving; last_dynamic_report() says what was done to the last frame.
//
// Tracking feedback: SetLastMatchCount(n) passes the last frame's matched count to the
// extractor plugins before the next extraction (SL-SLAM's adaptive threshold).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/dynamic_filter.h"
#include "cairn/frontend/feature_extractor.h"
#include "cairn/frontend/frame.h"
#include "cairn/frontend/registry.h"
#include "cairn/frontend/stereo.h"

namespace cairn::frontend {

namespace internal {
class DynamicStage;
}  // namespace internal

// The tracker's body frame in the dataset's (camera 0 of `rig`): identity, except mono, whose body
// frame sits at the camera centre, SE3(I, body_from_cam0.translation()) (see tracking_rig()).
// Ground truth in the tracker's frame is world_from_body * TrackedBodyOffset(mode, rig).
factors::SE3d TrackedBodyOffset(SensorMode mode, const factors::CameraRig& rig);

struct FrameBuilderOptions {
  SensorMode mode = SensorMode::kStereo;
  std::string features = "orb";     // extractor plugin name
  PluginOptions extractor_options;  // the plugin's extractor options
  StereoMatchingOptions stereo;
  double min_depth = 0.1;  // RGB-D: metres, >= 0
  double max_depth = 6.0;  // RGB-D: metres, > min_depth
  // Stereo: match the right image in Build() instead of on CompleteStereo().
  bool stereo_every_frame = false;
  // With stereo_every_frame: extract the right image in a persistent second thread.
  bool parallel_extraction = true;
  // Dynamic scenes: masks and the geometric filter (off by default).
  DynamicSceneOptions dynamic;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

class FrameBuilder {
 public:
  // `rig`: the dataset's cameras (mono/RGB-D: camera 0; stereo: cameras 0 and 1). Calls
  // options.Check(); creates the extractor plugin(s) (unknown names throw
  // std::invalid_argument listing the known ones); throws when the rig has too few cameras.
  FrameBuilder(FrameBuilderOptions options, const factors::CameraRig& rig,
               const PluginRegistry& plugins);
  ~FrameBuilder();
  FrameBuilder(const FrameBuilder&) = delete;
  FrameBuilder& operator=(const FrameBuilder&) = delete;

  // The rig the frames are expressed in: stereo: the rectified pair; otherwise camera 0 of the
  // input (mono: body frame at the camera centre).
  const factors::CameraRig& tracking_rig() const { return tracking_rig_; }
  // Stereo: the rectified baseline (m) and focal length (px); 0 otherwise.
  double baseline() const;
  double fx() const;

  // A new frame (ids 0, 1, ... in call order) with camera-0 features, depths (RGB-D, or stereo
  // when stereo_every_frame) and reset associations. images: mono / RGB-D one, stereo two; depth:
  // RGB-D only. dataset_masks: the dataset's dynamic masks per input camera (CV_8UC1, non-zero
  // on moving objects), or none; used by the dynamic stage (the ground_truth_mask provider, the
  // report's ground-truth counts). Throws std::invalid_argument for a wrong count, empty images,
  // other types or sizes than the rig's, and (naming the frame) a mask of another size.
  Frame Build(double timestamp, const std::vector<cv::Mat>& images, const cv::Mat& depth,
              const std::vector<cv::Mat>& dataset_masks = {});
  // Stereo: the deferred right-image rectification, extraction and matching (a no-op when done or
  // not stereo); adds its time to *extraction_ms when given.
  void CompleteStereo(Frame* frame, double* extraction_ms = nullptr);

  // Feedback to the extractor plugins (FeatureExtractor::SetLastMatchCount), both images.
  void SetLastMatchCount(int matches);

  // What the dynamic stage did to the last built frame (ran = false when dynamic is off).
  const DynamicFrameReport& last_dynamic_report() const;
  // Whether the mask provider needs the dataset's masks (Build's dataset_masks).
  bool NeedsDatasetMasks() const;

 private:
  class ExtractionWorker;  // one persistent thread (deterministic memory layout)

  // Camera 0's static-region mask in the tracking image (empty without a mask provider), and the
  // start of the dynamic stage's frame.
  cv::Mat BeginDynamic(const Frame& frame, const cv::Mat& image,
                       const std::vector<cv::Mat>& dataset_masks);
  // Extracts camera 0 of the tracking image (with `mask`) and runs the dynamic filter.
  FeatureSet ExtractCamera0(const cv::Mat& gray, const cv::Mat& mask, const cv::Mat& depth);

  void BuildStereo(const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& dataset_masks,
                   Frame* frame);
  void BuildMonoOrRgbd(const std::vector<cv::Mat>& images, const cv::Mat& depth,
                       const std::vector<cv::Mat>& dataset_masks, Frame* frame);
  void ReadDepth(const cv::Mat& depth, Frame* frame) const;
  // Takes the right rectified image and its features into `frame`, fills right_u and depth.
  void MatchStereo(const cv::Mat& right_rect, FeatureSet right_features, Frame* frame) const;
  void CheckSize(const cv::Mat& image, int camera, const std::string& what) const;

  FrameBuilderOptions options_;
  factors::CameraRig input_rig_;
  factors::CameraRig tracking_rig_;
  std::unique_ptr<StereoRectifier> rectifier_;
  std::unique_ptr<FeatureExtractor> extractor_;
  std::unique_ptr<FeatureExtractor> right_extractor_;
  std::unique_ptr<ExtractionWorker> right_worker_;
  std::unique_ptr<internal::DynamicStage> dynamic_;  // null when options.dynamic.enabled is false
  DynamicFrameReport no_dynamic_report_;
  std::int64_t next_frame_id_ = 0;
};

}  // namespace cairn::frontend
