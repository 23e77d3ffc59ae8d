// System: the facade that wires the pipeline's stages, threads and queues (DESIGN.md, "Data
// flow"): the Tracker (frontend/tracker.h; with its FrameBuilder, LocalMap and the
// LocalMapper's InsertKeyframe half), the LocalMapper's Process half (map upkeep, the window
// optimisation by backend::Smoother behind frontend::KeyframeOptimizer, redundant keyframe
// culling) and the loop-closer stage (frontend::LoopCloser when place recognition is configured:
// detection and verification; the correction and the global BA it triggers are applied by the
// mapping thread, docs/loop_closing.md).
//
//   system::SystemOptions options = system::LoadSystemOptions("examples/config/euroc.yaml");
//   system::System slam(options, dataset->rig());
//   for (...) slam.TrackStereo(t, left, right);
//   slam.Shutdown();
//   io::Trajectory trajectory = slam.Trajectory();
//
// Visual-inertial (inertial.enabled, modes stereo-inertial / rgbd-inertial;
// docs/visual_inertial.md): AddImu feeds the IMU stage before each image; it predicts the tracker's
// pose, gives each keyframe its preintegration and initialises the IMU in the mapping stage.
//
// Modes:
//  - real-time (deterministic = false), as ORB-SLAM: tracking runs in the caller's thread; each
//    keyframe update goes into a bounded queue (queue_capacity; the tracker waits only when it
//    is full) served by the mapping thread (LocalMapper::Process), which passes each finished
//    keyframe id into a second bounded queue (loop_queue_capacity) served by the loop-closer
//    thread. The tracker reads the smoother's results from the Map under its read lock (map.h)
//    at the start of the next frame after an update. Shutdown() drains both queues, in order,
//    and joins both threads.
//  - deterministic (deterministic = true): the same stages inline, in a fixed order: the
//    tracker's frame, then (for a keyframe) LocalMapper::Process, then the loop-closer stage,
//    then the tracker syncs; only the tracker's stereo extraction thread
//    (tracker.parallel_extraction, a pure function of the image) runs beside the caller, so two
//    runs on the same input give bit-identical trajectories, in two processes or in one (the
//    smoother's elimination order follows insertion order, never memory addresses).
//
// Trajectory(): one pose per frame that has one (tracked, or predicted while lost), in frame
// order, expressed relative to its reference keyframe and refreshed from the Map's latest
// keyframe poses (ORB-SLAM's trajectory output), world_from_body; a reference keyframe removed
// by redundant keyframe culling is replaced by its spanning-tree parent (the relative pose at
// removal). In mono mode the body frame's origin is the camera centre (Tracker::tracking_rig());
// `cairn run` moves the ground truth the same way before the ATE.
//
// Errors: bad options and images throw std::invalid_argument; a failure in the mapping or
// loop-closer thread is rethrown (std::runtime_error naming the stage) by the next Track* call
// or by Shutdown().
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/backend/global_bundle_adjustment.h"
#include "cairn/backend/loop_correction.h"
#include "cairn/backend/map.h"
#include "cairn/backend/smoother.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/keyframe_features.h"
#include "cairn/frontend/loop_closer.h"
#include "cairn/frontend/place_recognizer.h"
#include "cairn/frontend/registry.h"
#include "cairn/frontend/tracker.h"
#include "cairn/io/config.h"
#include "cairn/io/trajectory_io.h"
#include "cairn/system/inertial.h"

namespace cairn::system {

// Place recognition, shared by loop closing and relocalisation (config `place_recognition:
// {plugin: bow, options: {vocabulary: FILE, ...}}`, docs/place_recognition.md). No plugin: no
// loop closing and no relocalisation.
struct PlaceRecognitionOptions {
  std::string plugin;               // registry name of a PlaceRecognizer ("bow"); "" = none
  frontend::PluginOptions options;  // the plugin's options (bow: vocabulary, ...)
};

// Global BA after a loop: 10 iterations (ORB-SLAM), chi-square outlier rejection.
inline backend::GlobalBundleAdjustmentOptions LoopGlobalBundleAdjustmentDefaults() {
  backend::GlobalBundleAdjustmentOptions o;
  o.solver.max_iterations = 10;
  o.reject_outliers = true;
  return o;
}

struct SystemOptions {
  frontend::TrackerOptions tracker;  // tracker.mode selects TrackMono / TrackStereo / TrackRgbd
  backend::SmootherOptions smoother;
  PlaceRecognitionOptions place_recognition;
  // Loop detection and verification (frontend/loop_closer.h; `loop_closing: {...}`) and the
  // correction of the map (backend/loop_correction.h; `loop_correction: {...}`). Active when a
  // place recognizer is configured and loop_closing.enabled. The scale is fixed (SE(3)) except
  // in mono mode (Sim(3)).
  frontend::LoopClosingOptions loop_closing;
  backend::LoopCorrectionOptions loop_correction;
  // Global bundle adjustment after each loop (`loop_correction: {global_ba: ...,
  // global_ba_iterations: ...}`): inline in deterministic mode; in real-time mode on a copy of the
  // Map in a thread of its own, merged by the mapping thread when done (keyframes added meanwhile
  // corrected through the spanning tree), abandoned when a newer loop arrives.
  bool global_ba_after_loop = true;
  backend::GlobalBundleAdjustmentOptions global_ba = LoopGlobalBundleAdjustmentDefaults();
  // Relocalisation when tracking is lost (config `relocalization: {...}`,
  // docs/relocalization.md): on when a place recognizer is configured and enabled is true.
  frontend::RelocalizationOptions relocalization;
  // Visual-inertial operation (system/inertial.h; modes stereo-inertial and rgbd-inertial; the
  // config's `tracker: {mode: stereo-inertial}` sets inertial.enabled).
  InertialOptions inertial;
  bool deterministic = false;    // all stages inline (see the header comment)
  int queue_capacity = 4;        // real-time: keyframe updates waiting for the mapper (>= 1)
  int loop_queue_capacity = 16;  // real-time: keyframes waiting for the loop closer (>= 1)
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// "mono", "stereo", "rgbd", each optionally with "-inertial": sets tracker.mode and
// inertial.enabled; throws std::invalid_argument listing the known names.
void SetSensorMode(const std::string& name, SystemOptions* options);
// The mode's name as SetSensorMode reads it (e.g. "stereo-inertial").
std::string SensorModeName(const SystemOptions& options);

// Binds a YAML mapping (keys: deterministic, queue_capacity, loop_queue_capacity, tracker:
// {...}, smoother: {...}, place_recognition: {...}, relocalization: {...}, inertial: {...}; see
// docs/pipeline.md and docs/visual_inertial.md)
// into *options; unknown keys are errors (io::LoadOptions).
void BindSystemOptions(const io::ConfigNode& node, SystemOptions* options);
// Loads and Check()s a configuration file; throws io::ParseError naming the file, line and key.
SystemOptions LoadSystemOptions(const std::string& path, SystemOptions defaults = SystemOptions());

// One loop the System applied: the loop closer's verification and the correction's figures.
struct LoopRecord {
  frontend::LoopEvent event;
  backend::LoopCorrectionSummary correction;
  // How far the correction moved the query keyframe (m, degrees).
  double query_translation_correction = 0.0;
  double query_rotation_correction_deg = 0.0;
  // The global BA that followed (run = false: none, or abandoned for a newer loop).
  bool global_ba_run = false;
  backend::GlobalBundleAdjustmentSummary global_ba;
  double global_ba_seconds = 0.0;
};

// One frame of the run.
struct FrameRecord {
  frontend::FrameResult result;
  bool has_pose = false;
};

// One smoother update.
struct KeyframeRecord {
  backend::KeyframeId id = -1;
  double timestamp = 0.0;
  backend::SmootherSummary summary;
};

class System {
 public:
  // `rig`: the dataset's cameras (stereo: cameras 0 and 1). Throws std::invalid_argument for bad
  // options or an unknown feature plugin. `plugins` must outlive the System.
  System(SystemOptions options, const factors::CameraRig& rig,
         const frontend::PluginRegistry& plugins = frontend::BuiltinPlugins());
  ~System();  // Shutdown()s, swallowing worker errors
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  // Throw std::invalid_argument when called in another mode or after Shutdown().
  frontend::FrameResult TrackMono(double timestamp, const cv::Mat& image);
  frontend::FrameResult TrackStereo(double timestamp, const cv::Mat& left, const cv::Mat& right);
  frontend::FrameResult TrackRgbd(double timestamp, const cv::Mat& image, const cv::Mat& depth);
  // The dataset's dynamic masks of the next Track* call (frontend::Tracker::SetDatasetMasks;
  // docs/dynamic.md), one per input camera.
  void SetDatasetMasks(std::vector<cv::Mat> masks);
  // Records a frame that could not be read (a corrupt image): counted as lost, no pose.
  void RecordUnreadableFrame(double timestamp);
  // Visual-inertial modes: one IMU sample (body = IMU frame; gyro [rad/s], accel [m/s^2]). Give
  // the samples up to (and including) the first one at or after an image's time before that
  // image. A sample that is not finite, repeats or goes back in time is refused (counted in
  // Inertial(), returned, nothing thrown). Throws std::invalid_argument in a visual-only mode.
  frontend::ImuSampleStatus AddImu(double timestamp, const Eigen::Vector3d& gyro,
                                   const Eigen::Vector3d& accel);
  // The IMU stage's state (default-constructed in a visual-only mode).
  InertialStatus Inertial() const;

  // Drains both queues and stops the workers (idempotent).
  void Shutdown();

  // Every frame with a pose (see the header comment).
  io::Trajectory Trajectory() const;
  // Keyframe poses from the Map (TUM order by id).
  io::Trajectory KeyframeTrajectory() const;
  const std::vector<FrameRecord>& frames() const;
  // Smoother updates so far (copied under a lock).
  std::vector<KeyframeRecord> KeyframeRecords() const;
  // Keyframes removed by redundant keyframe culling so far, in removal order.
  std::vector<frontend::RemovedKeyframe> RemovedKeyframes() const;
  // The keyframe ids the loop-closer stage has received so far, in order.
  std::vector<backend::KeyframeId> LoopCloserKeyframes() const;
  // The features of every keyframe in the Map (filled by the mapping stage before the loop
  // closer receives the keyframe; thread-safe).
  const frontend::KeyframeFeatureStore& keyframe_features() const;
  // The place recognizer (null without place_recognition.plugin); its database holds the
  // keyframes the loop-closer stage has seen (their camera-0 features described), less those
  // culled since.
  const frontend::PlaceRecognizer* place_recognizer() const;
  // Loops applied so far (thread-safe), every verified loop candidate, accepted or rejected,
  // and the loop closer's counts (zero without loop closing).
  std::vector<LoopRecord> Loops() const;
  std::vector<frontend::LoopEvent> LoopEvents() const;
  frontend::LoopCloserSummary LoopSummary() const;
  // The back-end map (threading contract of map.h: hold map().ReadLock() while reading).
  const backend::Map& map() const;
  const frontend::Tracker& tracker() const;
  const SystemOptions& options() const;
  // The rig of the back-end (stereo: rectified).
  const factors::CameraRig& tracking_rig() const { return tracker().tracking_rig(); }

 private:
  struct Impl;  // stages, threads, queues and records
  frontend::FrameResult Track(double timestamp, const std::vector<cv::Mat>& images,
                              const cv::Mat& depth);

  std::unique_ptr<Impl> impl_;
};

}  // namespace cairn::system
