// System: the facade that wires the front-end tracker and the back-end smoother into a running
// visual SLAM (DESIGN.md, "Data flow").
//
//   system::SystemOptions options = system::LoadSystemOptions("examples/config/euroc.yaml");
//   system::System slam(options, dataset->rig());
//   for (...) slam.TrackStereo(t, left, right);
//   slam.Shutdown();
//   io::Trajectory trajectory = slam.Trajectory();
//
// Modes:
//  - real-time (deterministic = false): tracking runs in the caller's thread; keyframes go into a
//    bounded queue (queue_capacity; the tracker waits when it is full) served by one worker
//    thread that owns backend::Smoother. The tracker reads the smoother's results from the Map
//    under its read lock (map.h) at the start of the next frame after an update. Shutdown()
//    drains the queue and joins the worker.
//  - deterministic (deterministic = true): every keyframe is inserted inline, right after the
//    frame that made it, and the tracker syncs immediately; only the tracker's stereo extraction
//    thread (tracker.parallel_extraction, a pure function of the image) runs beside the caller,
//    so two runs on the same input give bit-identical trajectories, in two processes or in one
//    (the smoother's elimination order follows insertion order, never memory addresses).
//
// Trajectory(): one pose per frame that has one (tracked, or predicted while lost), in frame
// order, expressed relative to its reference keyframe and refreshed from the Map's latest
// keyframe poses (ORB-SLAM's trajectory output), world_from_body. In mono mode the body frame's
// origin is the camera centre (Tracker::tracking_rig()); `cairn run` moves the ground truth the
// same way before the ATE.
//
// Errors: bad options and images throw std::invalid_argument; a failure in the smoother worker is
// rethrown (std::runtime_error) by the next Track* call or by Shutdown().
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/backend/map.h"
#include "cairn/backend/smoother.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/frontend/registry.h"
#include "cairn/frontend/tracker.h"
#include "cairn/io/config.h"
#include "cairn/io/trajectory_io.h"

namespace cairn::system {

struct SystemOptions {
  frontend::TrackerOptions tracker;  // tracker.mode selects TrackMono / TrackStereo / TrackRgbd
  backend::SmootherOptions smoother;
  bool deterministic = false;  // all stages inline (see the header comment)
  int queue_capacity = 4;      // real-time: keyframes waiting for the smoother (>= 1)
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Binds a YAML mapping (keys: deterministic, queue_capacity, tracker: {...}, smoother: {...};
// see docs/pipeline.md) into *options; unknown keys are errors (io::LoadOptions).
void BindSystemOptions(const io::ConfigNode& node, SystemOptions* options);
// Loads and Check()s a configuration file; throws io::ParseError naming the file, line and key.
SystemOptions LoadSystemOptions(const std::string& path, SystemOptions defaults = SystemOptions());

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
  // Records a frame that could not be read (a corrupt image): counted as lost, no pose.
  void RecordUnreadableFrame(double timestamp);

  // Drains the keyframe queue and stops the worker (idempotent).
  void Shutdown();

  // Every frame with a pose (see the header comment).
  io::Trajectory Trajectory() const;
  // Keyframe poses from the Map (TUM order by id).
  io::Trajectory KeyframeTrajectory() const;
  const std::vector<FrameRecord>& frames() const { return frames_; }
  // Smoother updates so far (copied under a lock).
  std::vector<KeyframeRecord> KeyframeRecords() const;
  // The back-end map (threading contract of map.h: hold map().ReadLock() while reading).
  const backend::Map& map() const { return smoother_->map(); }
  const frontend::Tracker& tracker() const { return *tracker_; }
  const SystemOptions& options() const { return options_; }
  // The rig of the back-end (stereo: rectified).
  const factors::CameraRig& tracking_rig() const { return tracker_->tracking_rig(); }

 private:
  frontend::FrameResult Track(double timestamp, const std::vector<cv::Mat>& images,
                              const cv::Mat& depth);
  void OnKeyframe(frontend::KeyframeMessage message);
  void Apply(frontend::KeyframeMessage message);
  void WorkerLoop();
  void RethrowWorkerError();

  SystemOptions options_;
  std::unique_ptr<frontend::Tracker> tracker_;
  std::unique_ptr<backend::Smoother> smoother_;
  std::vector<FrameRecord> frames_;
  std::atomic<std::uint64_t> map_version_{0};
  std::uint64_t synced_version_ = 0;
  bool shut_down_ = false;

  mutable std::mutex records_mutex_;
  std::vector<KeyframeRecord> keyframe_records_;

  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<frontend::KeyframeMessage> queue_;
  bool stop_ = false;
  bool busy_ = false;
  std::exception_ptr worker_error_;
  std::thread worker_;
};

}  // namespace cairn::system
